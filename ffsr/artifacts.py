"""Every output path, named once, and the loading of what later stages read (the learned exports load
through ``ffsr.learn.export.load_den`` / ``load_dkn``, so that a stage which never reads a model does not
depend on that code).

Stages, tests and the DVC consistency test call these; nothing else spells a folder name. ``out`` is the
stage's ``out_dir`` (a path, or the string ``${out_dir}`` when dvc.yaml is checked).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from ffsr import data
from ffsr.io import InputDataError, require_file

PathLike = str | os.PathLike


def robot_dir(out: PathLike) -> Path:
    return Path(out) / "robot"


def urdf_path(out: PathLike, robot_name: str) -> Path:
    return robot_dir(out) / f"{robot_name}.urdf"


def sim_dir(out: PathLike) -> Path:
    return Path(out) / "sim"


def trajectories_path(out: PathLike) -> Path:
    return sim_dir(out) / "trajectories.parquet"


def dataset_dir(out: PathLike) -> Path:
    return Path(out) / "dataset"


def den_name(layers: int) -> str:
    return f"den_l{layers}"


def dkn_name(d: int) -> str:
    return f"dkn_d{d}"


def seeded(name: str, seed: int) -> str:
    """A trained model's name for training seed ``seed``: the name itself for seed 0 (the pipeline's own models,
    whose paths never change), ``<name>_seed<k>`` for another."""
    return name if seed == 0 else f"{name}_seed{seed}"


def seed_root(out: PathLike, seed: int, gains: str = "paper") -> Path:
    """Where the closed-loop stages write what they ran on training seed ``seed``'s models: ``out`` itself for
    seed 0, ``out/seeds/seed<k>`` (the same layout: control/, monte_carlo/, ...) for another; with the tuned gains
    (``controller.gains=tuned``) the same under ``out/tuned/``."""
    base = Path(out) if gains == "paper" else Path(out) / gains
    return base if seed == 0 else base / "seeds" / f"seed{seed}"


def tuning_dir(out: PathLike, method: str) -> Path:
    """The tuning study of controller ``method`` (stage `tune`)."""
    return Path(out) / "tuning" / method


def tuned_gains_path(out: PathLike, method: str) -> Path:
    """Controller ``method``'s tuned gains: what ``controller.gains=tuned`` sets (stage `tune`)."""
    return tuning_dir(out, method) / "best.yaml"


def models_dir(out: PathLike) -> Path:
    return Path(out) / "models"


def model_dir(out: PathLike, name: str) -> Path:
    """Folder of the trained model ``name`` (a registry name: den_l3, dkn_d30, dkn_d40_state_bz, ...)."""
    return models_dir(out) / name


def den_dir(out: PathLike, layers: int) -> Path:
    return models_dir(out) / den_name(layers)


def dkn_dir(out: PathLike, d: int) -> Path:
    return models_dir(out) / dkn_name(d)


def prediction_dir(out: PathLike) -> Path:
    """Every model's prediction error against horizon (stage `prediction`)."""
    return Path(out) / "prediction"


def tables_dir(out: PathLike) -> Path:
    return Path(out) / "tables"


def report_path(out: PathLike) -> Path:
    """The whole reproduction in one page (stage `tables`)."""
    return Path(out) / "report.md"


def report_pages_dir(out: PathLike) -> Path:
    """The report's sections, a page each (stage `tables`), linked from ``report_path``."""
    return Path(out) / "report"


def claims_path(out: PathLike) -> Path:
    """Every claim of the report as data: text, holds, numbers (stage `tables`)."""
    return Path(out) / "claims.json"


def metrics_dir(out: PathLike) -> Path:
    """What `dvc metrics show` prints: a file per claim and per controller (stage `tables`, ffsr/report/metrics.py)."""
    return Path(out) / "metrics"


def case_name(case: int, variant: str = "") -> str:
    """case<n>, or case<n>_<variant> for a declared variant of it (``case.variant``, e.g. paper_scale)."""
    return f"case{case}" + (f"_{variant}" if variant else "")


def control_dir(out: PathLike, case: int, variant: str = "") -> Path:
    """Closed-loop results of paper case 1 (fixed point) or 2 (circle), or of a variant of it."""
    return Path(out) / "control" / case_name(case, variant)


def paper_scale_dir(out: PathLike) -> Path:
    """The reconstruction of the cases at the paper's scale (``ffsr.scale``)."""
    return Path(out) / "paper_scale"


def monte_carlo_dir(out: PathLike) -> Path:
    return Path(out) / "monte_carlo"


def model_swap_dir(out: PathLike) -> Path:
    return Path(out) / "model_swap"


def monte_carlo_store(out: PathLike, key: str) -> Path:
    """Finished Monte Carlo episodes of the inputs hashed as ``key`` (ffsr.study.store)."""
    return store_dir(out, "monte_carlo", key)


def robustness_dir(out: PathLike) -> Path:
    """The robustness map (stage `robustness`)."""
    return Path(out) / "robustness"


def capture_dir(out: PathLike) -> Path:
    """The satellite-capture scenario (stage `capture`)."""
    return Path(out) / "capture"


def adaptation_dir(out: PathLike) -> Path:
    """What online self-learning buys (stage `adaptation`)."""
    return Path(out) / "adaptation"


def store_dir(out: PathLike, study: str, key: str) -> Path:
    """Finished units of a sharded study (``monte_carlo``, ``robustness``, ``capture``) of the inputs hashed as
    ``key`` (ffsr.study.store); no stage's output, so a dvc repro that removes the study's folder keeps them."""
    return Path(out) / ".cache" / study / key


def recordings_dir(out: PathLike, *parts: str) -> Path:
    """Rerun recordings of a stage, e.g. ``recordings_dir(out, "train", den_name(3))``."""
    return Path(out).joinpath("recordings", *parts)


# -- loading --------------------------------------------------------------------------------------

def load_dataset(out: PathLike) -> tuple[dict, data.Normalization]:
    """Splits and train-split normalisation from out/dataset, with one-line errors."""
    ds = dataset_dir(out)
    for name in data.SPLITS:
        require_file(ds / f"{name}.parquet", "dataset")
    stats_path = require_file(ds / "stats.json", "dataset")
    try:
        splits = {name: data.read_trajectories(ds / f"{name}.parquet") for name in data.SPLITS}
        norm = data.Normalization.from_dict(json.loads(stats_path.read_text())["normalization"])
    except Exception as e:
        raise InputDataError(f"{ds}: {e}") from None
    for name, df in splits.items():
        if len(df) < 20:
            raise InputDataError(f"{ds / (name + '.parquet')}: too few rows ({len(df)})")
    return splits, norm


def load_checkpoint(cls, path: Path, producer: str):
    """A LightningModule from its checkpoint, in eval mode; one-line errors."""
    require_file(path, producer)
    try:
        module = cls.load_from_checkpoint(path, map_location="cpu", weights_only=True)   # never unpickle code
    except Exception as e:
        raise InputDataError(f"{path}: not a readable checkpoint ({type(e).__name__})") from None
    module.eval()
    return module


def load_metrics(path: Path, producer: str, required: tuple[str, ...] = ()) -> dict:
    """A stage's metrics.json; names the producer when it is missing, unreadable or lacks a key."""
    require_file(path, producer)
    try:
        m = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise InputDataError(f"{path}: {e}") from None
    missing = [k for k in required if k not in m]
    if missing:
        raise InputDataError(f"{path}: no {', '.join(missing)} (written by another version? rerun `{producer}`)")
    return m
