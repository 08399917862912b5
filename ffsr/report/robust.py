"""Robust summaries beside the Monte Carlo's means: per controller, each metric's mean, median and interquartile mean
(IQM, the mean of the middle half: ``ffsr.study.inference.iqm``) over its finished runs, and the tail named where it
decides the mean.

A tail decides a mean where the mean lies more than ``TAIL_RATIO`` times the median away from it, or where the worst
``TAIL_SHARE`` of the runs carry more than half of the metric's sum (read only from 1 / ``TAIL_SHARE`` runs on, so that
the worst share is more than one run): the mean then reads the few worst runs, and the median and IQM read the rest. The worst runs are named by their draw, so a reader can open them.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ffsr.report.claims import Block
from ffsr.report.tables import markdown
from ffsr.study.inference import iqm

METRICS = ("rmse", "itse", "isci", "attitude_disturbance")
TAIL_RATIO = 2.0    # mean / median beyond this: the mean reads its tail
TAIL_SHARE = 0.05   # the worst 5 % of the runs ...
TAIL_WEIGHT = 0.5   # ... carrying more than half of the sum: the tail decides the mean


def robust_table(episodes: pd.DataFrame, controllers: dict, metrics=METRICS) -> pd.DataFrame:
    """Per controller of ``controllers`` (in order) and metric: runs, mean, median, IQM over the finished runs, and the
    share of the sum the worst ``TAIL_SHARE`` of them carry."""
    rows = []
    for v in controllers:
        g = episodes[(episodes.variant == v) & ~episodes.failed.astype(bool)]
        for m in metrics:
            x = np.sort(g[m].to_numpy(float))[::-1]
            x = x[np.isfinite(x)]
            if not len(x):
                continue
            worst = max(1, math.ceil(TAIL_SHARE * len(x)))
            total = x.sum()
            rows.append({"variant": v, "metric": m, "runs": len(x), "mean": float(x.mean()),
                         "median": float(np.median(x)), "iqm": float(iqm(x)),
                         "worst_share": float(x[:worst].sum() / total) if total > 0 else 0.0, "worst_runs": worst})
    return pd.DataFrame(rows, columns=["variant", "metric", "runs", "mean", "median", "iqm", "worst_share",
                                       "worst_runs"])


def decided_by_tail(r) -> bool:
    """Whether a :func:`robust_table` row's mean is decided by its tail."""
    mean, median, share = float(r["mean"]), float(r["median"]), float(r["worst_share"])
    return bool(median > 0 and mean / median > TAIL_RATIO or r["runs"] * TAIL_SHARE >= 1 and share > TAIL_WEIGHT)


def lines(episodes: pd.DataFrame, controllers: dict, draw: str = "episode") -> list[Block]:
    """The robust summaries' table and a sentence per mean its tail decides, naming the worst runs by ``draw``
    (with ``train_seed`` where the episodes pool several seeds)."""
    t = robust_table(episodes, controllers)
    if t.empty:
        return []
    label = lambda v: controllers[v]["label"]   # noqa: E731
    view = pd.DataFrame([{"controller": label(v), **{m.upper(): _cell(g.set_index("metric").loc[m]) for m in g.metric}}
                         for v, g in t.groupby("variant", sort=False)])
    out: list[Block] = [f"Robust summaries over the finished runs: mean; median; IQM (the mean of the middle half). "
                        f"A mark (*) where the tail decides the mean: mean over {TAIL_RATIO:g}x the median, or the worst "
                        f"{TAIL_SHARE:.0%} of the runs carrying over {TAIL_WEIGHT:.0%} of the sum.", "", markdown(view), ""]
    for r in t[[decided_by_tail(r) for _, r in t.iterrows()]].itertuples():
        g = episodes[(episodes.variant == r.variant) & ~episodes.failed.astype(bool)].nlargest(r.worst_runs, r.metric)
        where = ", ".join(f"draw {int(e[draw])}" + (f" seed {int(e['train_seed'])}" if "train_seed" in g else "")
                          for _, e in g.head(5).iterrows())
        out.append(f"- {label(r.variant)}'s mean {r.metric.upper()} is decided by its tail: the worst {r.worst_runs} of "
                   f"{r.runs} runs carry {r.worst_share:.0%} of it ({where}{' ...' if r.worst_runs > 5 else ''}). Its "
                   f"median is {r.median:.3g} against a mean of {r.mean:.3g}.")
    return out + [""]


def _cell(r) -> str:
    mark = " *" if decided_by_tail(r) else ""
    return f"{r['mean']:.3g}; {r['median']:.3g}; {r['iqm']:.3g}{mark}"
