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


def sentence(r, label: str) -> str:
    """One bad episode in words, from its row (a measure the diagnosis has no value for is left out)."""
    head = f"- {label}, seed {r.train_seed}, draw {r.episode} ({r.kind}): {WHAT[r.outcome]}"
    if r.outcome == "faulted":
        return head + "."
    reach = (f"it reached the {SETTLE_BAND * 100:g} cm band at {r.reach_time:.1f} s" if _finite(r.reach_time)
             else f"it never reached the {SETTLE_BAND * 100:g} cm band")
    when = f" at {r.onset_time:.1f} s ({reach})" if _finite(r.onset_time) else f" ({reach})"
    box = (f"the joints {_num(r.box_excursion_onset)} data half-ranges from the box's centre then (1 = the data's "
           f"edge), {_num(r.box_excursion_max)} at most" if _finite(r.box_excursion_onset)
           else f"the joints up to {_num(r.box_excursion_max)} data half-ranges from the box's centre (1 = the "
                "data's edge)")
    den = (f"the DEN's error against J_g {100 * r.den_error_onset:.0f} % there, {100 * r.den_error_max:.0f} % at most"
           if _finite(r.den_error_onset) else f"the DEN's error against J_g up to {100 * r.den_error_max:.0f} %")
    lifted = (f"the lifted model's one-step error {_num(r.lifted_error_before_onset)} in the second before, "
              f"{_num(r.lifted_error_max)} at most" if _finite(r.lifted_error_before_onset)
              else f"the lifted model's one-step error up to {_num(r.lifted_error_max)}")
    return (f"{head}{when}; {box} (its target was placed at {_num(r.target_box_excursion)}); {den}; {lifted}; joint "
            f"{r.rate_joint} reaches {_num(r.rate_max)} rad/s; torques at the limit {r.saturation_share:.0%} of the "
            f"run; {int(r.qp_failures)} QP failures. On the nominal Jacobian it is {r.nominal_jacobian_outcome}, on "
            f"the nominal input matrix {r.nominal_input_outcome}: **{r.cause}**.")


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
    lines = ["Every main controller's episodes that went bad on each training seed (`ffsr.metrics.outcome`: lost "
             "the target after reaching it, ended with a torque at its limit, ended beyond five tolerances, or "
             "faulted), each rerun with its diagnostics and on the nominal robot's Jacobian and input matrix in place "
             "of the learned ones (docs/monte_carlo.md, \"Bad episodes\"; monte_carlo/bad_episodes.csv per seed). "
             "A failure is carried by the model whose nominal stand-in repairs it.", "",
             markdown(pd.DataFrame(rows)), ""]
    lines += [sentence(r, label.get(r.variant, r.variant)) for r in bad.sort_values(["variant", "train_seed",
                                                                                      "episode"]).itertuples()]
    worst = df[df.worst & ~df.outcome.isin(BAD)]
    if not worst.empty:
        lines += ["", "Worst episodes (by RMSE) that did not go bad: " + "; ".join(
            f"{label.get(r.variant, r.variant)} seed {r.train_seed} draw {r.episode} ({r.outcome}, final error "
            f"{100 * r.final_error:.2g} cm)" for r in worst.itertuples()) + "."]
    if not bad[bad.variant == reference].empty:
        lines += ["", f"{label.get(reference, reference)}'s worst bad episode of seed 0 beside the same draw on the "
                  f"nominal models: `rerun outputs/recordings/monte_carlo/{reference}_bad.rrd`."]
    return lines
