"""One runner for every study: the store, the shards, the workers, the lockstep batches and the progress line.

A :class:`Study` declares what is particular to it: its name, how many units it has, how one unit is drawn
(cheap, deterministic: the draw of unit u never depends on who runs it), the rows a chunk of units gives, and
which of its settings decide no number (left out of the store's key). :func:`run_study` does the rest:
it names the store by the hash of the inputs, runs the units it is missing (its shard's, or all) in chunks of
``batch`` over ``workers`` spawned processes, and reads every unit back once all are there.
"""
from __future__ import annotations

import logging
import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import pandas as pd
from tqdm import tqdm

from ffsr import artifacts
from ffsr.config import StudyRunSettings
from ffsr.io import config_hash
from ffsr.study import store

log = logging.getLogger(__name__)


class Study(Protocol):
    """A study's declaration; picklable (it travels to the workers once)."""

    name: str                        # the store's folder under out_dir/.cache and the progress label
    not_hashed: tuple[str, ...]      # keys of its own settings node that decide no number

    @property
    def units(self) -> int: ...

    def draw(self, unit: int) -> Any:
        """Unit ``unit``'s draw (plant, start, reference): deterministic and cheap."""
        ...

    def rows(self, chunk: list[int]) -> dict[int, list[dict]]:
        """The rows of each unit of ``chunk`` (its plants in lockstep where the study can)."""
        ...


def hashed_node(node: dict, study: Study) -> dict:
    """A study's settings node without the keys that decide no number (how it is run, the report's levels)."""
    skip = set(StudyRunSettings.model_fields) | set(study.not_hashed)
    return {k: v for k, v in node.items() if k not in skip}


@dataclass
class StudyRun:
    """What :func:`run_study` did: the store, its key, the units of this run and how many it computed; ``frame``
    holds every unit's rows (None for a single shard)."""

    key: str
    store: Path
    units: list[int]
    computed: int
    frame: pd.DataFrame | None


def chunks(units: list[int], size: int, workers: int) -> list[list[int]]:
    """``units`` in consecutive chunks of at most ``size``, and at least one per worker when there are enough (a
    lockstep batch is one job; a unit's rows do not depend on its chunk)."""
    size = max(1, min(size, -(-len(units) // max(1, workers))))
    return [units[i:i + size] for i in range(0, len(units), size)]


_WORKER: dict = {}


def _init(study: Study, where: Path) -> None:
    _WORKER["study"], _WORKER["store"] = study, where


def _job(chunk: list[int]) -> int:
    _write(_WORKER["study"], _WORKER["store"], chunk)
    return len(chunk)


def _write(study: Study, where: Path, chunk: list[int]) -> None:
    for unit, rows in study.rows(chunk).items():
        store.write_unit(where, unit, rows)


def run_study(study: Study, out: Path, inputs: dict, run: StudyRunSettings) -> StudyRun:
    """Run what is missing of ``study`` (its shard ``run.shard``, or every unit) into the store named by the hash
    of ``inputs`` (everything that decides its numbers), then read every unit back (all shards only)."""
    key = config_hash(inputs)
    where = artifacts.store_dir(out, study.name, key)
    mine = store.shard_units(study.units, run.shard, run.num_shards)
    todo = store.pending(where, mine)
    workers = run.workers or (os.cpu_count() or 1 if run.shard < 0 else 1)
    label = study.name if run.shard < 0 else f"{study.name} shard {run.shard}/{run.num_shards}"
    log.info("%s: %d units, %d stored, %d to run on %d workers (store %s)", label, len(mine), len(mine) - len(todo),
             len(todo), workers, where)
    for u in todo:   # every draw is cheap: an impossible setting fails here, before any unit runs
        study.draw(u)
    bar = tqdm(total=len(todo), desc=label, unit="unit", dynamic_ncols=True)
    parts = chunks(todo, run.batch, workers)
    try:
        if workers <= 1 or len(parts) <= 1:
            for c in parts:
                _write(study, where, c)
                bar.update(len(c))
        else:
            with ProcessPoolExecutor(min(workers, len(parts)), mp_context=mp.get_context("spawn"),
                                     initializer=_init, initargs=(study, where)) as pool:
                for f in as_completed([pool.submit(_job, c) for c in parts]):
                    bar.update(f.result())
    finally:
        bar.close()
    frame = store.read_units(where, range(study.units)) if run.shard < 0 else None
    return StudyRun(key, where, mine, len(todo), frame)
