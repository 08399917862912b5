"""Training seeds (docs/seeds.md): the numbers the report counts over seeds. Seed 0 is the pipeline's own models;
every other seed k trained the same rows again (``models/<name>_seed<k>``) and reran the closed loop on them
(``out_dir/seeds/seed<k>/``). The sentences are ``ffsr.report.seeds``'s.

- :func:`spread` and :func:`case_over_seeds`: a number's seed-0 value, median and range over the seeds;
- :func:`claim_counts`: every claim of the report evaluated per seed, "holds in k of n";
- :func:`pooled_episodes`: the Monte Carlo episodes over (plant draw, training seed) pairs, draw for draw the same
  plants on every seed (common random numbers), numbered so that a pair's variants stay paired;
- :func:`rate_interval` and :func:`with_rate_intervals`: a success rate's interval over seeds that does not
  collapse at 0 or 1.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ffsr.report.claims import STATES, state_of
from ffsr.study.inference import clopper_pearson, wilson
from ffsr.study.stats import subsets

SETTLED = "settling_time"     # a case run settles where its error stays in the band before the end (finite)


def spread(values: dict[int, float]) -> dict:
    """Seed 0's value, then the median, mean, min and max over every seed that has one."""
    v = np.array([x for x in values.values() if x is not None and np.isfinite(x)], float)
    return {"seed0": values.get(0, np.nan), "median": float(np.median(v)) if len(v) else np.nan,
            "mean": float(v.mean()) if len(v) else np.nan, "min": float(v.min()) if len(v) else np.nan,
            "max": float(v.max()) if len(v) else np.nan, "seeds": len(v)}


def learning_over_seeds(metrics: dict[int, dict[int, dict]], key: str, row: str) -> pd.DataFrame:
    """Per table row (``metrics[row value][seed]``: that model's metrics.json): ``key``'s spread over seeds."""
    return pd.DataFrame([{row: r, **spread({k: m[key] for k, m in per_seed.items()})}
                         for r, per_seed in metrics.items()])


def case_over_seeds(tables: dict[int, pd.DataFrame], metrics=("rmse", "itse", "isci")) -> pd.DataFrame:
    """Per controller of a case (``tables[seed]``: that seed's control/case<n>/metrics.csv): RMSE, ITSE and ISCI at
    seed 0 and their median and range over seeds, and in how many seeds the run settled (never failed, and its
    error stayed in the band before the end)."""
    rows = []
    for method in tables[0].method:
        per = {k: t.set_index("method").loc[method] for k, t in tables.items() if method in set(t.method)}
        row = {"method": method, "seeds": len(per)}
        for m in metrics:
            s = spread({k: (np.nan if r["failed"] else float(r[m])) for k, r in per.items()})
            row |= {f"{m}_seed0": s["seed0"], f"{m}_median": s["median"], f"{m}_min": s["min"], f"{m}_max": s["max"]}
        row["settled"] = sum(bool(not r["failed"] and np.isfinite(float(r[SETTLED]))) for r in per.values())
        row["settled_seeds"] = " ".join(str(k) for k, r in per.items()
                                        if not r["failed"] and np.isfinite(float(r[SETTLED])))
        rows.append(row)
    return pd.DataFrame(rows)


def claim_counts(per_seed: dict[int, dict[str, dict]]) -> pd.DataFrame:
    """Every claim (``per_seed[seed]``: that seed's claims.json, name -> {text, holds, ...}) with seed 0's verdict,
    in how many of the seeds that evaluated it it holds, and its status: a finding only where it holds in every
    seed that evaluated it (the rule, chosen before the seeds were run: all of them); and the share of training runs
    where it holds, k of n's two-sided 95 % Clopper-Pearson interval; ``states`` counts the seeds in each state
    (holds, contradicted, tied, not shown: ``ffsr.report.claims``)."""
    names = list(dict.fromkeys(n for claims in per_seed.values() for n in claims))
    rows = []
    for n in names:
        verdicts = {k: c[n]["holds"] for k, c in per_seed.items() if n in c and c[n]["holds"] is not None}
        text = next(c[n]["text"] for c in per_seed.values() if n in c)
        k, total = sum(bool(v) for v in verdicts.values()), len(verdicts)
        seed0 = verdicts.get(0)
        states = [state_of(c[n]) for k_, c in per_seed.items() if k_ in verdicts]
        status = ("not tested" if not total else "seed 0 only" if total == 1 else
                  "finding" if k == total else "holds in no seed" if k == 0 else "depends on the seed")
        low, high = clopper_pearson(k, total)
        rows.append({"claim": n, "text": text, "seed0": seed0, "holds": k, "evaluated": total, "status": status,
                     "share_low": low, "share_high": high, "states": state_counts(states),
                     "changes": bool(total > 1 and seed0 is not None and (seed0 and k < total or not seed0 and k > 0)),
                     "seeds_holding": " ".join(str(s) for s, v in verdicts.items() if v)})
    return pd.DataFrame(rows, columns=["claim", "text", "seed0", "holds", "evaluated", "status", "share_low",
                                       "share_high", "states", "changes", "seeds_holding"])


def state_counts(states: list[str]) -> str:
    """"contradicted 3, not shown 2": how many of ``states`` are in each state, most first (one state: its name)."""
    order = {s: i for i, s in enumerate(STATES)}
    counts = sorted(pd.Series(states, dtype=object).value_counts().items(), key=lambda sn: (-sn[1], order.get(sn[0], 9)))
    return str(counts[0][0]) if len(counts) == 1 else ", ".join(f"{s} {n}" for s, n in counts)


def rate_interval(successes: np.ndarray, runs: np.ndarray, confidence: float) -> tuple[float, float, float]:
    """The pooled success rate over seeds (``successes[i]`` of ``runs[i]`` on seed i) and its Wilson interval at the
    effective number of runs: the N runs divided by the design effect, the cluster-robust variance of the pooled rate
    (S / (S - 1) sum n_i^2 (p_i - p)^2 / N^2, the seed the cluster) over the binomial one (p (1 - p) / N), between 1
    and N / S. Seeds that agree count every run; seeds that differ count fewer, down to one per seed. Where every
    run succeeds (or none does) the spread cannot be estimated and every run counts: the interval then answers for
    these runs, and the seeds' per-seed rates beside it show whether another training run would differ. The
    two-stage bootstrap's interval collapses to a point there; this one does not."""
    successes, runs = np.asarray(successes, float), np.asarray(runs, float)
    keep = runs > 0
    successes, runs = successes[keep], runs[keep]
    n = runs.sum()
    if n == 0:
        return (np.nan, np.nan, np.nan)
    p = successes.sum() / n
    s = len(runs)
    binomial = p * (1 - p) / n
    robust = s / (s - 1) * float(np.sum(runs ** 2 * (successes / runs - p) ** 2)) / n ** 2 if s > 1 else 0.0
    effect = min(max(1.0, robust / binomial), n / s) if binomial > 0 else 1.0
    low, high = wilson(p * n / effect, n / effect, confidence)
    return float(p), low, high


def with_rate_intervals(summary: pd.DataFrame, episodes: pd.DataFrame, confidence: float,
                        ablation_draws: int) -> pd.DataFrame:
    """``summary`` (``ffsr.study.stats.summarize`` of the pooled ``episodes``) with each row's success interval the
    design-effect Wilson one of :func:`rate_interval` over the seeds of the row's subset (``ffsr.study.stats.subsets``)."""
    parts = subsets(episodes, ablation_draws)
    out = summary.copy()
    for i, r in out.iterrows():
        g = parts[r.targets]
        by = g[g.variant == r.variant].groupby("train_seed").success
        _, out.at[i, "success_ci_low"], out.at[i, "success_ci_high"] = rate_interval(
            by.sum().to_numpy(), by.count().to_numpy(), confidence)
    return out


def pooled_episodes(frames: dict[int, pd.DataFrame]) -> tuple[pd.DataFrame, int]:
    """The Monte Carlo episodes of every seed (``frames[seed]``: its episodes.parquet) on the draws all seeds ran,
    as one study over (draw, seed) pairs: ``episode`` becomes draw * S + the seed's index, so each pair's
    variants stay paired, draws < n stay the first n * S episodes (the ablation subset), and ``train_seed`` and
    ``draw`` keep where a row came from. Returns the frame and the draws per seed."""
    seeds = sorted(frames)
    draws = min(int(f.episode.max()) + 1 for f in frames.values())
    parts = []
    for i, k in enumerate(seeds):
        f = frames[k][frames[k].episode < draws].copy()
        f.insert(0, "train_seed", k)
        f.insert(1, "draw", f.episode)
        f["episode"] = f.draw * len(seeds) + i
        parts.append(f)
    return pd.concat(parts, ignore_index=True).sort_values(["episode", "variant"], kind="stable"), draws
