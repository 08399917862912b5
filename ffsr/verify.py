"""Did this workspace reproduce the committed run? Per stage: identical (DVC finds every output's hash equal to
``dvc.lock``'s), equal within tolerance (the bytes differ, the numbers agree with the committed ``reference/`` to
``RTOL``), within training noise (a stage trained, or run on models trained, over training seeds: its metrics lie
where another training run's would, :func:`within_training_noise`), or differs (what, and by how much).

DVC says which outputs changed (``dvc status``); what DVC cannot say is whether a change matters, so every
output's numbers are read the same way for the reference and for the check (:func:`numbers`): a JSON's numeric
leaves, a CSV's numeric cells (rows named by their text columns), a parquet's and an export's per-column mean,
std, min and max, a YAML's numeric leaves. Wall clocks, figures, recordings (they carry their own ids), checkpoints and logs are no numbers
of a run. ``python -m pipelines.verify refresh=true`` writes the reference of the workspace (docs/reproducibility.md).
"""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ffsr.io import InputDataError
from ffsr.study.inference import prediction_interval

RTOL = 1e-9      # relative: last-bit noise of a different kernel (~1e-15 in the data, ~1e-12 downstream) is far below
ATOL = 1e-10     # absolute floor for roundoff-sized quantities (momentum drift ~1e-11)
CLOCK = re.compile(r"wall|solve_ms|step_ms|controller_time|finished_unix|time_s\b|_seconds_wall")
SKIPPED = (".png", ".rrd", ".ckpt", ".md", ".urdf")
SKIPPED_PARTS = ("logs", "recordings", "provenance.json", "timing.csv", "timings")


def _flat(prefix: str, obj, out: dict) -> None:
    if isinstance(obj, dict):
        for k, v in obj.items():
            _flat(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _flat(f"{prefix}[{i}]", v, out)
    elif isinstance(obj, (bool, int, float)) and obj is not None:
        out[prefix] = float(obj)


def _frame_numbers(df: pd.DataFrame, per_row: bool) -> dict[str, float]:
    """A table's numbers: each numeric cell named ``<row>/<column>`` (the row by its text columns), or for a long
    table (per_row False) each numeric column's mean, std, min and max."""
    num = [c for c in df.columns if pd.api.types.is_numeric_dtype(df[c]) and not CLOCK.search(str(c))]
    text = [c for c in df.columns if c not in num and not pd.api.types.is_numeric_dtype(df[c])]
    out = {}
    if not per_row:
        for c in num:
            x = df[c].to_numpy(float)
            x = x[np.isfinite(x)]
            out |= {f"{c}.{s}": float(f(x)) if len(x) else math.nan
                    for s, f in (("mean", np.mean), ("std", np.std), ("min", np.min), ("max", np.max))}
        return out
    for i, r in df.iterrows():
        name = "/".join(str(r[c]) for c in text) or str(i)
        if any(CLOCK.search(str(r[c])) for c in text):   # a row that holds a clock (adaptation's step time)
            continue
        out |= {f"{name}/{c}": float(r[c]) for c in num}
    return out


def file_numbers(path: Path) -> dict[str, float]:
    """The numbers of one output file (empty for what is not a number of the run)."""
    if path.suffix in SKIPPED or any(p in SKIPPED_PARTS for p in path.parts) or path.name in SKIPPED_PARTS:
        return {}
    try:
        if path.suffix == ".json":
            out: dict = {}
            _flat("", json.loads(path.read_text()), out)
            return {k: v for k, v in out.items() if not CLOCK.search(k)}
        if path.suffix == ".yaml":   # the tuned gains (out_dir/tuning/<controller>/best.yaml)
            import yaml
            out = {}
            _flat("", yaml.safe_load(path.read_text()), out)
            return out
        if path.suffix == ".csv":
            return _frame_numbers(pd.read_csv(path), per_row=True)
        if path.suffix == ".parquet":
            return _frame_numbers(pd.read_parquet(path), per_row=False)
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                return {f"{k}.{s}": float(f(z[k].astype(float))) for k in z.files if np.issubdtype(z[k].dtype, np.number)
                        and z[k].size for s, f in (("mean", np.mean), ("std", np.std), ("min", np.min), ("max", np.max))}
    except Exception as e:
        raise InputDataError(f"{path}: not readable ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})")
    return {}


def numbers(root: Path, outs: list[str]) -> dict[str, dict[str, float]]:
    """Every number of a stage's outputs ``outs`` (paths relative to ``root``, files or folders), by file."""
    out = {}
    for o in outs:
        p = Path(root) / o
        for f in sorted(f for f in p.rglob("*") if f.is_file()) if p.is_dir() else [p] if p.is_file() else []:
            if got := file_numbers(f):
                out[f.relative_to(root).as_posix()] = got
    return out


def flat(by_file: dict[str, dict[str, float]]) -> dict[str, float]:
    return {f"{f}:{k}": v for f, nums in by_file.items() for k, v in nums.items()}


@dataclass(frozen=True)
class Verdict:
    stage: str
    state: str        # identical | equal within tolerance | within training noise | differs | not verified
    detail: str = ""

    def line(self, width: int) -> str:
        return f"{self.stage:<{width}}  {self.state}" + (f" ({self.detail})" if self.detail else "")


def _close(a: float, b: float) -> bool:
    if a == b:                        # an infinity equals itself (a run that never settles, on both)
        return True
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    if math.isinf(a) or math.isinf(b):   # inf against a finite number, or -inf: not within any tolerance
        return False
    return abs(a - b) <= RTOL * max(abs(a), abs(b)) + ATOL


def compare(reference: dict, got: dict) -> tuple[bool, str]:
    """(all within tolerance, the largest relative difference and where, or what differs); both by file."""
    reference, got = flat(reference), flat(got)
    missing = sorted(set(reference) - set(got))
    extra = sorted(set(got) - set(reference))
    if missing or extra:
        what = f"{len(missing)} numbers missing, e.g. {missing[0]}" if missing else f"{len(extra)} new, e.g. {extra[0]}"
        return False, what
    worst, where = 0.0, ""
    for k, a in reference.items():
        b = got[k]
        if not _close(a, b):
            return False, f"{k}: {b:.10g} against {a:.10g} (relative {abs(a - b) / max(abs(a), abs(b), 1e-300):.1e})"
        rel = abs(a - b) / max(abs(a), abs(b)) if a != b and not math.isnan(a) else 0.0
        if rel > worst:
            worst, where = rel, k
    return True, f"largest relative difference {worst:.1e} at {where}" if where else "the numbers are equal"


NOISE_LEVEL = 0.95   # the family-wise level of the training-noise band: a rerun like the seeds passes with this chance
SEEDS_STAGE = re.compile(r"^(?P<base>.+)_seeds@(?P<seed>\d+)(?:-(?P<item>.+))?$")
SEED_ROOT = re.compile(r"seeds/seed\d+/")       # out_dir/seeds/seed<k>/: a closed-loop stage on seed k's models
SEED_NAME = re.compile(r"_seed\d+(?=/)")         # models/<name>_seed<k>/: seed k's model


def seed_family(stage: str, stages: list[str]) -> list[str]:
    """The stages that ran ``stage``'s work on another training seed's models, with ``stage`` itself: ``train_den@3``
    and ``train_den_seeds@<k>-3``, ``monte_carlo`` and ``monte_carlo_seeds@<k>``; just ``[stage]`` where none did."""
    m = SEEDS_STAGE.match(stage)
    base, item = (m["base"], m["item"]) if m else (stage.split("@")[0], stage.split("@")[1] if "@" in stage else None)
    zero = f"{base}@{item}" if item else base
    others = [s for s in stages if (n := SEEDS_STAGE.match(s)) and n["base"] == base and n["item"] == item]
    return ([zero] if zero in stages else []) + others


def seed_metrics(by_file: dict[str, dict[str, float]]) -> dict[str, float]:
    """A stage's metrics (its metrics.json files), named without the training seed in their path, so that the same
    metric of another seed's stage has the same name."""
    return {f"{SEED_NAME.sub('', SEED_ROOT.sub('', f))}:{k}": v
            for f, nums in by_file.items() if Path(f).name == "metrics.json" for k, v in nums.items()}


def within_training_noise(family: list[dict], got: dict, level: float = NOISE_LEVEL) -> tuple[bool, str]:
    """Do the rerun's metrics (``got``: a stage's numbers by file) lie where one more training run's would? ``family``:
    the committed numbers of the same stage on every training seed. The rule: every metric that every seed has lies
    inside its prediction interval from the S committed seeds (normal, Student's t at S - 1 degrees of freedom) at
    level ``level`` ** (1 / K) for K metrics (Sidak: a rerun drawn like the seeds passes with probability ``level``).
    Returns the verdict and a detail naming the rule, or the first metric outside."""
    per_seed = [seed_metrics(f) for f in family]
    mine = seed_metrics(got)
    keys = [k for k in mine if all(k in p for p in per_seed) and all(np.isfinite(p[k]) for p in per_seed)]
    if len(per_seed) < 2 or not keys:
        return False, "no metrics of other training seeds to compare with"
    each = level ** (1 / len(keys))
    worst, where = -1.0, ""
    for k in keys:
        lo, hi = prediction_interval([p[k] for p in per_seed], each)
        v = mine[k]
        inside = lo <= v <= hi or _close(v, lo) or _close(v, hi)   # a metric no seed moves: equal within tolerance
        if not inside or not np.isfinite(v):
            return False, (f"{k}: {v:.6g} outside the training-noise band [{lo:.6g}, {hi:.6g}] of the {len(per_seed)} "
                           f"committed training seeds (rule: every metric inside its {each:.4f} prediction interval, "
                           f"{level:.0%} over the {len(keys)} metrics)")
        edge = 0.0 if hi == lo else abs(v - (lo + hi) / 2) / ((hi - lo) / 2)
        if edge > worst:
            worst, where = edge, k
    return True, (f"all {len(keys)} metrics inside the prediction interval of the {len(per_seed)} committed training "
                  f"seeds, {level:.0%} over the metrics (Student's t, Sidak); nearest its edge: {where}, "
                  f"{worst:.0%} of the half-width")
