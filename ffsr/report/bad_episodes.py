"""The Monte Carlo's bad episodes over training seeds, each told from its diagnosis (``ffsr.studies.diagnose``, the
monte_carlo stage's bad_episodes.csv): when it went bad, how far from the data the arm was, how wrong each learned
model was there, and which model the same draw recovers on when the nominal robot's stands in for it.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.metrics import BAD_OUTCOMES as BAD
from ffsr.metrics import SETTLE_BAND
from ffsr.report.tables import markdown

WHAT = {"lost": "lost the target after reaching it", "saturated": "ended with a torque at its limit",
        "far": "ended far from the target", "faulted": "stopped on a numerical fault"}


def _num(v, f: str = ".2g") -> str:
    return "-" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:{f}}"


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float, np.floating)) and bool(np.isfinite(v))


def row(r, label: str) -> dict:
    """One bad episode as a table row, from its diagnosis (a measure the diagnosis has no value for is "-")."""
    pct = lambda v: "-" if not _finite(v) else f"{100 * v:.0f} %"   # noqa: E731
    out = {"controller": label, "seed": int(r.train_seed), "draw": int(r.episode), "kind": r.kind,
           "outcome": r.outcome}
    if r.outcome == "faulted":
        return out
    return out | {
        "went bad at [s]": _num(r.onset_time, ".1f"),
        f"reached {SETTLE_BAND * 100:g} cm at [s]": _num(r.reach_time, ".1f") if _finite(r.reach_time) else "never",
        "box: onset / max / target": f"{_num(r.box_excursion_onset)} / {_num(r.box_excursion_max)} / "
                                     f"{_num(r.target_box_excursion)}",
        "DEN error: onset / max": f"{pct(r.den_error_onset)} / {pct(r.den_error_max)}",
        "lifted error: before / max": f"{_num(r.lifted_error_before_onset)} / {_num(r.lifted_error_max)}",
        "fastest joint [rad/s]": f"{r.rate_joint}: {_num(r.rate_max)}",
        "at the limit": f"{r.saturation_share:.0%}", "QP failures": int(r.qp_failures),
        "nominal J / nominal B": f"{r.nominal_jacobian_outcome} / {r.nominal_input_outcome}",
        "carried by": f"**{r.cause}**"}


def section(frames: dict[int, pd.DataFrame | None], controllers: dict, reference: str) -> list[str]:
    """Per seed and controller, how many episodes went bad and what carries them; every bad one told."""
    parts = [f.assign(train_seed=k) for k, f in sorted(frames.items()) if f is not None and not f.empty]
    if not parts:
        return ["No Monte Carlo episode was diagnosed (`mc.diagnose=0`, or no bad_episodes.csv)."]
    df = pd.concat(parts, ignore_index=True)
    bad = df[df.outcome.isin(BAD)]
    label = {c: spec["label"] for c, spec in controllers.items()}
    seeds = sorted(frames)
    rows = []
    for c in controllers:
        g = bad[bad.variant == c]
        rows.append({"controller": label[c], **{f"seed {k}": int((g.train_seed == k).sum()) for k in seeds},
                     **{o: int((g.outcome == o).sum()) for o in BAD},
                     "carried by": ", ".join(f"{v} {n}" for v, n in g.cause.value_counts().items()) or "-"})
    lines = ["Every main controller's episodes that went bad on each training seed, by outcome "
             "(`ffsr.metrics.outcome`: lost after reaching the target, a torque at its limit at the end, ended beyond "
             "five tolerances, or faulted). Each was rerun with its diagnostics, then with the nominal robot's "
             "Jacobian and input matrix in place of the learned ones (docs/monte_carlo.md). A failure is carried by "
             "the model whose nominal stand-in repairs it; monte_carlo/bad_episodes.csv has every number.", "",
             markdown(pd.DataFrame(rows)), ""]
    if not bad.empty:
        lines += ["Each bad episode: when it went bad, and the joints' distance from the data's box in data half-ranges "
                  "(1 = the data's edge) at the onset, at most, and where its target was placed. Then the DEN's error "
                  "against J_g and the lifted model's one-step error, the fastest joint, the share of torques at the "
                  "limit, and its outcome on the nominal Jacobian and on the nominal input matrix.", "",
                  markdown(pd.DataFrame([row(r, label.get(r.variant, r.variant)) for r in
                                         bad.sort_values(["variant", "train_seed", "episode"]).itertuples()])), ""]
    worst = df[df.worst & ~df.outcome.isin(BAD)]
    if not worst.empty:
        lines += ["", "Worst episodes (by RMSE) that did not go bad: " + "; ".join(
            f"{label.get(r.variant, r.variant)} seed {r.train_seed} draw {r.episode} ({r.outcome}, final error "
            f"{100 * r.final_error:.2g} cm)" for r in worst.itertuples()) + "."]
    if not bad[bad.variant == reference].empty:
        lines += ["", f"{label.get(reference, reference)}'s worst bad episode of seed 0 beside the same draw on the "
                  f"nominal models: `rerun outputs/recordings/monte_carlo/{reference}_bad.rrd`."]
    return lines
