"""Stage `dataset`: split the simulated trajectories and fit normalisation.

``dataset.split=trajectory`` (default) shuffles whole trajectories into train/val/test; ``split=window``
cuts every trajectory into windows of ``dataset.window`` steps and shuffles those (then the ``traj``
column of the split files names the window). Reads out_dir/sim/trajectories.parquet, or ``dataset.source`` (a parquet of your own with the columns of
``ffsr.data.TRAJECTORY_COLUMNS``, e.g. a real robot's logs; a wrong schema is refused with the missing
columns listed); writes
out_dir/dataset/{train,val,test}.parquet and out_dir/dataset/stats.json (split unit ids, row counts,
train-split mean/std per column).
"""
from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig

from ffsr import artifacts, data
from ffsr.config import ConfigError, DatasetSettings, StageSettings
from ffsr.io import InputDataError, atomic_dir, require_file, write_json
from pipelines._app import entry, launch, settings

log = logging.getLogger(__name__)


def run(cfg: DictConfig) -> dict:
    stage, s = settings(cfg, StageSettings, DatasetSettings)
    out = Path(stage.out_dir)
    src = require_file(artifacts.trajectories_path(out), "simulate") if not s.source else Path(s.source)
    if not src.is_file():
        raise ConfigError(f"dataset.source: no such file {src}")
    try:
        df = data.read_trajectories(src)
        units = data.split_units(df["traj"].to_numpy(), df["step"].to_numpy(), s.split, s.window)
        splits = data.split_by_trajectory(units, s.val_fraction, s.test_fraction, stage.seed)
    except Exception as e:  # corrupt parquet, wrong schema, too few trajectories
        raise InputDataError(f"{src}: {e}") from None
    if s.split == "window":
        df = df.assign(traj=units.astype(df["traj"].dtype))
    train = df[df.traj.isin(splits["train"])]
    norm = data.Normalization.fit(train, data.NORMALIZED_COLUMNS)
    stats = {"splits": {k: v.tolist() for k, v in splits.items()},
             "rows": {}, "normalization": norm.to_dict(), "seed": stage.seed,
             "split": s.split, "window": s.window, "val_fraction": s.val_fraction, "test_fraction": s.test_fraction}
    with atomic_dir(artifacts.dataset_dir(out)) as d:
        for name in data.SPLITS:
            part = df[df.traj.isin(splits[name])].reset_index(drop=True)
            data.write_parquet(part, d / f"{name}.parquet")
            stats["rows"][name] = len(part)
        write_json(d / "stats.json", stats)
    log.info("split %s trajectories into %s rows", {k: len(v) for k, v in splits.items()}, stats["rows"])
    return stats


main = entry(run, "dataset")


if __name__ == "__main__":
    launch(main, "dataset")
