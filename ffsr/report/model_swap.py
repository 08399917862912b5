"""The report's section on the model swap (stage model_swap, docs/seeds.md): which network carries a training seed's
closed-loop result. For each controller whose Monte Carlo success differs between the seeds' own models, the best
and the worst seed's networks crossed (2 x 2, the same draws), paired tests of swapping one network at a time, the
draws that fail only on the worst seed split by what they have in common, and the seeds' model properties beside
their success."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ffsr.report.claims import CONTRADICTED, HOLDS, NOT_SHOWN, Block, Claim, Section
from ffsr.report.inputs import not_run, stage_outputs
from ffsr.report.numbers import signed
from ffsr.report.tables import markdown
from ffsr.study.inference import holm, mcnemar_p

KEY, TITLE = "model_swap", "Which network carries a training seed's closed-loop result"


def section(d: Path, significance: float) -> Section:
    """The section from the model_swap stage's folder ``d`` (or a line saying it has not run)."""
    out = stage_outputs(d, "model_swap")
    if out is None:
        return Section(KEY, TITLE, not_run("model_swap", "docs/seeds.md"))
    frame, models = out.parquet("episodes.parquet"), out.csv("models.csv")
    return Section(KEY, TITLE, sentences(frame, models, out.labels, significance))


def success_grid(frame: pd.DataFrame, method: str) -> pd.DataFrame:
    """Success rate of ``method`` per pairing: rows the DEN's seed, columns the lifted model's."""
    g = frame[frame.method == method]
    return g.pivot_table(index="den_seed", columns="dkn_seed", values="success", aggfunc="mean")


def _successes(frame: pd.DataFrame, method: str, den: int, dkn: int) -> pd.Series:
    g = frame[(frame.method == method) & (frame.den_seed == den) & (frame.dkn_seed == dkn)]
    return g.set_index("episode").success.astype(bool).sort_index()


def swap_tests(frame: pd.DataFrame, method: str, worst: int, best: int) -> dict[str, tuple[float, float]]:
    """Swapping one network of the worst seed's pair for the best seed's, paired by draw (McNemar): the success
    change and p of the DKN swapped (DEN kept) and of the DEN swapped (DKN kept)."""
    base = _successes(frame, method, worst, worst)
    out = {}
    for what, (den, dkn) in (("lifted model", (worst, best)), ("DEN", (best, worst))):
        other = _successes(frame, method, den, dkn).reindex(base.index)
        out[what] = (float(other.mean() - base.mean()), mcnemar_p(other.to_numpy(), base.to_numpy()))
    return out


def split(frame: pd.DataFrame, method: str, worst: int, best: int) -> pd.DataFrame:
    """The draws, split by what the per-draw analysis asks: all, fixed and circle targets, the nearer and the farther
    half of the targets, each with how many draws fail only on the worst seed's models (and only on the best's),
    the worst seed's mean share of steps at the torque limit and its DEN's Jacobian error on those draws."""
    w = frame[(frame.method == method) & (frame.den_seed == worst) & (frame.dkn_seed == worst)].set_index("episode")
    b = frame[(frame.method == method) & (frame.den_seed == best) & (frame.dkn_seed == best)].set_index("episode")
    w, b = w.sort_index(), b.reindex(w.index)
    only_worst = ~w.success.astype(bool) & b.success.astype(bool)
    only_best = w.success.astype(bool) & ~b.success.astype(bool)
    near = w.target_distance <= w.target_distance.median()
    groups = {"all": np.ones(len(w), bool), "fixed": (w.kind == "fixed").to_numpy(),
              "circle": (w.kind == "circle").to_numpy(), "nearer half": near.to_numpy(), "farther half": (~near).to_numpy()}
    rows = []
    for name, m in groups.items():
        fail = only_worst.to_numpy() & m
        ok = (w.success.astype(bool) & b.success.astype(bool)).to_numpy() & m
        rows.append({"draws": name, "n": int(m.sum()), f"fail only on seed {worst}": int(fail.sum()),
                     f"fail only on seed {best}": int((only_best.to_numpy() & m).sum()),
                     "failed runs (fault)": int((w.failed.to_numpy() & fail).sum()),
                     "torque limit share, failing": _mean(w.torque_limit_share[fail]),
                     "torque limit share, both succeed": _mean(w.torque_limit_share[ok]),
                     "DEN error, failing": _mean(w.psi_error[fail]), "DEN error, both succeed": _mean(w.psi_error[ok])})
    return pd.DataFrame(rows)


def _mean(x: pd.Series) -> float:
    x = x.to_numpy(float)
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else float("nan")


def sentences(frame: pd.DataFrame, models: pd.DataFrame, labels: dict, significance: float) -> list[Block]:
    seeds = sorted(set(frame.den_seed))
    draws = frame.episode.nunique()
    # a controller whose own pairs' success differs between the worst and the best seed (McNemar below the level)
    lines: list[Block] = [
        f"Every training seed's DEN (the Jacobian model of eq. 22) crossed with every seed's lifted model (the DKN), "
        f"{len(seeds)} x {len(seeds)} pairings on the same {draws} Monte Carlo draws; the diagonal is each seed's own "
        "study (model_swap/episodes.parquet, summary.csv, models.csv). Success rate per pairing (rows: the DEN's "
        "seed, columns: the lifted model's):", ""]
    varying, steady = [], []
    for method in dict.fromkeys(frame.method):
        grid = success_grid(frame, method)
        diagonal = pd.Series({k: grid.loc[k, k] for k in seeds})
        view = grid.map(lambda v: f"{v:.0%}")
        view.index = [f"DEN seed {k}" for k in view.index]
        view.columns = [f"DKN seed {k}" for k in view.columns]
        lines += [f"**{labels.get(method, method)}**", "", markdown(view.reset_index(names="")), ""]
        worst, best = int(diagonal.idxmin()), int(diagonal.idxmax())
        own_best = _successes(frame, method, best, best)
        p = mcnemar_p(own_best.to_numpy(), _successes(frame, method, worst, worst).reindex(own_best.index).to_numpy())
        if p < significance:
            varying.append((method, worst, best, diagonal))
        else:
            steady.append(f"{labels.get(method, method)} ({diagonal.min():.0%}-{diagonal.max():.0%}, McNemar p = {p:.2g})")
    if steady:
        lines += [f"- The same success on every seed's own pair, within the draws' noise: {'; '.join(steady)}.", ""]
    if not varying:
        return lines + ["- No controller's success differs between the seeds' own models: nothing to attribute."]
    tests = {(m, what): r for m, worst, best, _ in varying for what, r in swap_tests(frame, m, worst, best).items()}
    adjusted = dict(zip(tests, holm([p for _, p in tests.values()])))
    carriers: set[str] = set()
    lines.append(f"Swapping one network at a time from the worst seed's pair to the best seed's, paired by draw "
                 f"(McNemar, Holm over the {len(tests)} swaps):")
    lines.append("")
    for method, worst, best, diagonal in varying:
        name = labels.get(method, method)
        (d_dkn, p_dkn), (d_den, p_den) = tests[(method, "lifted model")], tests[(method, "DEN")]
        a_dkn, a_den = adjusted[(method, "lifted model")], adjusted[(method, "DEN")]
        grid = success_grid(frame, method)
        dkn_effect = float(np.mean([grid.loc[a].max() - grid.loc[a].min() for a in seeds]))
        den_effect = float(np.mean([grid[b].max() - grid[b].min() for b in seeds]))
        by_dkn = a_dkn < significance and abs(d_dkn) > abs(d_den) and not a_den < significance
        by_den = a_den < significance and abs(d_den) > abs(d_dkn) and not a_dkn < significance
        evidence = (f"seed {worst}'s own pair {diagonal[worst]:.0%}, seed {best}'s {diagonal[best]:.0%}; seed {best}'s "
                    f"lifted model with seed {worst}'s DEN {signed(d_dkn, '.0%')} (p = {p_dkn:.2g}, Holm {a_dkn:.2g}), seed "
                    f"{best}'s DEN with seed {worst}'s lifted model {signed(d_den, '.0%')} (p = {p_den:.2g}, Holm {a_den:.2g}); "
                    f"over all pairings the lifted model's seed moves success by {dkn_effect:.0%} on average, the "
                    f"DEN's by {den_effect:.0%}")
        carriers.add("dkn" if by_dkn else "den" if by_den else "both")
        lines.append(Claim(f"{name}'s success follows the training seed of its lifted model (DKN), not of its DEN",
                           by_dkn, evidence, "" if by_dkn else "it follows the DEN" if by_den else
                           "neither swap alone carries the difference",
                           HOLDS if by_dkn else CONTRADICTED if by_den else NOT_SHOWN))
        t = split(frame, method, worst, best)
        lines += ["", f"{name}: the draws that fail only on seed {worst}'s models against seed {best}'s (the "
                  "worst seed's runs: mean share of steps at the torque limit, its DEN's mean ||Psi - J_g|| / ||J_g||):",
                  "", markdown(t.round(4)), ""]
    lines += model_lines(models, frame, [m for m, *_ in varying], labels, carriers)
    return lines


def orders_as(prop, success) -> bool:
    """Does ``prop`` order the seeds as ``success`` does (or reversed)? Every pair of seeds with a lower and a higher
    success must have a lower and a higher ``prop`` respectively (all the same way); seeds tied in success constrain
    nothing, a tie in ``prop`` across two different successes breaks the order."""
    prop, success = np.asarray(prop, float), np.asarray(success, float)
    pairs = [(i, j) for i in range(len(success)) for j in range(len(success)) if success[i] < success[j]]
    return bool(pairs) and any(all(sign * (prop[j] - prop[i]) > 0 for i, j in pairs) for sign in (1, -1))


def chance_of_order(success) -> float:
    """The probability that a property with distinct random values orders the seeds as ``success`` does (or reversed):
    2 x the product of the tied groups' factorials / S!."""
    counts = pd.Series(np.asarray(success, float)).value_counts()
    ties = math.prod(math.factorial(int(c)) for c in counts)
    return min(1.0, (2 if len(counts) > 1 else 1) * ties / math.factorial(len(success)))


def model_lines(models: pd.DataFrame, frame: pd.DataFrame, methods: list[str], labels: dict,
                carriers: set[str] = frozenset()) -> list[Block]:
    """The seeds' networks beside their own pair's success: which measured property of a model tells a bad one
    before a study runs on it. A property separates the seeds where it orders them as the success does (reversed or
    not, :func:`orders_as`) for every controller; a random one does so with :func:`chance_of_order`, which the line
    says. Where the swap showed one network carries every difference (``carriers``: {"dkn"} or {"den"}), only that
    network's properties are candidates. The line after it applies the rule training already has, the lowest
    validation error, to the seeds: the seed it would select and that seed's success."""
    seeds = sorted(models.seed)
    own = {m: {k: float(frame[(frame.method == m) & (frame.den_seed == k) & (frame.dkn_seed == k)].success.mean())
               for k in seeds} for m in methods}
    t = models.set_index("seed").loc[seeds]
    for m in methods:
        t[f"success {labels.get(m, m)}"] = [own[m][k] for k in seeds]
    carrier = next(iter(carriers)) if len(carriers) == 1 and carriers <= {"dkn", "den"} else None
    props = [c for c in models.columns if c != "seed" and (carrier is None or c.startswith(f"{carrier}_"))]
    left_out = ({"dkn": " (the DEN's left out: the swap shows it does not carry the difference)",
                 "den": " (the DKN's left out: the swap shows it does not carry the difference)"}[carrier]
                if carrier else "")
    separating = [c for c in props if all(orders_as(t[c], list(own[m].values())) for m in methods)]
    view = t.T.reset_index(names="per seed")
    view.columns = ["per seed", *(f"seed {k}" for k in seeds)]
    chance = max(chance_of_order(list(own[m].values())) for m in methods)
    lines: list[Block] = [
        "**The seeds' networks and their own pair's success** (model_swap/models.csv): the training metrics and "
        "the lifted model's largest |eigenvalue| of A, and of CB (12 x 6: DK-FOSMC inverts it, eq. 31) the ratio of "
        "its position to its rate rows (the plant's: dT / 2), its smallest singular value and condition number.",
        "", markdown(view), "",
        f"- Properties ordered over the {len(seeds)} seeds as the success is (seeds tied in success in either order)"
        f"{left_out}: {', '.join(separating) or 'none'}. By chance a property orders {len(seeds)} seeds so (or "
        f"reversed) with probability {chance:.2g}, so about {chance * len(props):.2g} of these {len(props)} would: "
        + ("a lead to test on more seeds, not a selection rule." if chance * len(props) >= 0.05 else
           "more than chance, and still a rule found on these seeds, to be confirmed on seeds that did not pick it.")]
    for c in (c for c in props if "_val_" in c):
        pick = int(t[c].astype(float).idxmin())
        lines.append(f"- Selecting by the lowest {c} picks seed {pick}: " + "; ".join(
            f"{labels.get(m, m)} {own[m][pick]:.0%} (the seeds' best {max(own[m].values()):.0%}, median "
            f"{np.median(list(own[m].values())):.0%})" for m in methods) + ".")
    return lines
