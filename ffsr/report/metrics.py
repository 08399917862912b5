"""What `dvc metrics show` prints: a table a person reads, and `dvc metrics diff` the claims whose verdict moved.

DVC prints one row per metrics file and one column per key, the union over the files; so the tables stage writes
a folder of small files that share a few keys (out_dir/metrics/, the pipeline's only metrics):

- ``claims/<claim>.json``, one per claim: ``seed0`` (1 holds on seed 0's models, 0 does not hold, absent where not
  tested), ``seeds_holding`` and ``seeds`` (over the training seeds, where the claim was tested on more than seed 0)
  (a claim tested once over the pooled seeds has neither; one that counts the seeds itself gives its own count)
  and ``verdict`` for the paper's closed-loop claims (1 reproduced, 0 depends on the seed or the reading, -1 not
  reproduced: ``ffsr.report.readings``);
- ``controllers/<controller>.json``, one per controller: its case metrics (seed 0, the paper's gains) and its Monte
  Carlo success rate and means.

Everything else a stage writes (metrics.json per stage, claims.json with its text) stays an output in git, not a
DVC metric.
"""
from __future__ import annotations

import math

import pandas as pd

VERDICT_CODE = {"reproduced": 1, "not reproduced": -1}
CASE_KEYS = ("rmse", "itse", "isci")
MC_KEYS = ("rmse", "itse", "isci")


def verdict_code(verdict: str) -> int | None:
    """1 reproduced, -1 not reproduced, 0 depends on the seed or on the reading; None when not tested."""
    if not verdict or verdict == "not tested":
        return None
    return VERDICT_CODE.get(verdict, 0)


def claim_files(claims: dict, over_seeds: pd.DataFrame | None) -> dict[str, dict]:
    """File name (without .json) -> its keys, one per claim of ``claims`` (``claims_json``'s, with ``verdict`` where the
    readings gave one); ``over_seeds``: tables/claims_over_seeds.csv's rows (claim, holds: the seeds holding it,
    evaluated: the seeds testing it)."""
    seeds = {} if over_seeds is None else {r.claim: r for r in over_seeds.itertuples()}
    out = {}
    for name, c in claims.items():
        row: dict = {}
        if c.get("counted"):   # the claim counts the seeds itself
            row["seeds_holding"], row["seeds"] = (int(x) for x in c["counted"])
        elif c.get("holds") is not None and not c.get("pooled"):
            row["seed0"] = int(bool(c["holds"]))
        s = seeds.get(name)
        if s is not None and int(s.evaluated) > 1 and not _missing(s.holds):
            row["seeds_holding"], row["seeds"] = int(s.holds), int(s.evaluated)
        code = verdict_code(c.get("verdict", ""))
        if code is not None:
            row["verdict"] = code
        if row:
            out[name.replace("/", "__")] = row
    return out


def _missing(x) -> bool:
    return x is None or (isinstance(x, float) and math.isnan(x)) or x == ""


def controller_files(cases: dict[int, pd.DataFrame], mc_summary: pd.DataFrame | None) -> dict[str, dict]:
    """Controller -> its keys: ``case<n>_<metric>`` from each case's metrics.csv (seed 0), ``mc_success`` and
    ``mc_<metric>`` (means over every episode) from the Monte Carlo's summary.csv; NaN left out."""
    out: dict[str, dict] = {}
    for n, m in sorted(cases.items()):
        for r in m.itertuples():
            row = out.setdefault(r.method, {})
            for k in CASE_KEYS:
                v = getattr(r, k, float("nan"))
                if isinstance(v, (int, float)) and math.isfinite(v):
                    row[f"case{n}_{k}"] = float(v)
    if mc_summary is not None:
        for r in mc_summary[mc_summary.targets == "all"].itertuples():
            if "@" in r.variant or "[" in r.variant:   # an ablation's model or a reading, not a controller's row
                continue
            row = out.setdefault(r.variant, {})
            row["mc_success"] = float(r.success_rate)
            for k in MC_KEYS:
                v = getattr(r, f"{k}_mean", float("nan"))
                if math.isfinite(v):
                    row[f"mc_{k}"] = float(v)
    return out
