"""Where a study's units live while it runs: one parquet file per unit under a folder named by the hash of
everything that decides its numbers (the settings, the model files, and exactly the source files a unit runs:
the import closure of the study's module, of the closed-loop set-up every study builds its controllers and
models from (``UNIT_ENTRIES``) and of the run's plug-ins, so editing a controller, a model's inference or the
plant starts a new store, and editing the report, a plot or the docs reruns nothing).

So a shard (units u with u % num_shards == shard) that finished, or a unit that finished before an
interruption, is never recomputed, whoever ran it (a joblib or submitit job, a dvc repro), and a change of any
input starts a new folder instead of mixing old units with new ones.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path
from typing import Iterable

import pandas as pd

from ffsr import provenance


def file_digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# what a unit of every study runs besides its study's module, which reaches the set-up only through objects it is
# handed (``ClosedLoop.setup``): the set-up (``ffsr.cases``: the registries, so every controller, every model's
# inference, the loop, the plant and its compiled integrator), the lockstep batch, and the pinned CPU kernels
UNIT_ENTRIES = ("ffsr/cases.py", "ffsr/study/lockstep.py", "ffsr/kernels.py")


def unit_code(entry: Path, plugin_sources: Iterable[Path] = ()) -> set[Path]:
    """The source files one unit runs: the modules ``entry`` (a study's module) and ``UNIT_ENTRIES`` import (the
    loop, the plant, the registered controllers and models, the metrics), and the plug-in modules with what they
    import."""
    files = provenance.import_closure([entry, *(provenance.ROOT / e for e in UNIT_ENTRIES)], ("ffsr",))
    for src in plugin_sources:
        files |= provenance.import_closure([src], ("ffsr", provenance.top_package(src) or "ffsr"))
    return files


def made_from(setup, out: Path, entry: Path, plugin_sources: Iterable[Path] = ()) -> dict:
    """What a study's numbers are made from besides its settings: the digests of the model files (relative to
    ``out``) and of the code a unit runs (from ``entry``). Part of every store key."""
    return {"files": {Path(f).relative_to(out).as_posix(): file_digest(f) for f in setup.inputs(out)},
            "code": provenance.digest(unit_code(entry, plugin_sources))}


def shard_units(units: int, shard: int, num_shards: int) -> list[int]:
    """Units of ``shard`` (every one for shard = -1)."""
    return list(range(units)) if shard < 0 else list(range(shard, units, num_shards))


def unit_file(store: Path, unit: int) -> Path:
    return Path(store) / f"episode_{unit:05d}.parquet"


def pending(store: Path, units: Iterable[int]) -> list[int]:
    return [u for u in units if not unit_file(store, u).is_file()]


def write_unit(store: Path, unit: int, rows: list[dict]) -> None:
    """Atomic: a killed writer leaves no file, so the unit reruns."""
    target = unit_file(store, unit)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.tmp-", dir=target.parent)
    os.close(fd)
    try:
        pd.DataFrame(rows).to_parquet(tmp, index=False, compression="zstd")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def read_units(store: Path, units: Iterable[int]) -> pd.DataFrame:
    return pd.concat([pd.read_parquet(unit_file(store, u)) for u in units], ignore_index=True)
