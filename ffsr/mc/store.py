"""Where Monte Carlo episodes live while the study runs: one parquet file per episode under a folder
named by the hash of everything that decides its numbers (the settings, the model files, and exactly the
source files an episode runs: the import closure of ffsr/mc/episodes.py and of the run's plug-ins, so
editing the report or a plot reruns nothing).

So a shard (episodes e with e % num_shards == shard) that finished, or an episode that finished
before an interruption, is never recomputed, whoever ran it (a joblib or submitit job, a dvc repro),
and a change of any input starts a new folder instead of mixing old episodes with new ones.
"""
from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable, Iterable

import pandas as pd
from tqdm import tqdm

from ffsr import provenance

EPISODE_CODE = Path(__file__).resolve().parent / "episodes.py"


def file_digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def episode_code(plugin_sources: Iterable[Path] = (), entry: Path = EPISODE_CODE) -> set[Path]:
    """The source files one episode runs: every module ``entry`` (ffsr/mc/episodes.py, or the robustness
    map's or the capture scenario's module) imports (the loop, the plant, the registered controllers and
    models, the metrics), and the plug-in modules with what they import."""
    files = provenance.import_closure([entry], ("ffsr",))
    for src in plugin_sources:
        files |= provenance.import_closure([src], ("ffsr", provenance.top_package(src) or "ffsr"))
    return files


def code_digest(plugin_sources: Iterable[Path] = (), entry: Path = EPISODE_CODE) -> str:
    """Hash of :func:`episode_code`: a change of what an episode runs invalidates stored episodes."""
    return provenance.digest(episode_code(plugin_sources, entry))


def made_from(setup, out: Path, plugin_sources: Iterable[Path] = (), entry: Path = EPISODE_CODE) -> dict:
    """What a study's numbers are made from besides its settings: the digests of the model files (relative to
    ``out``) and of the code an episode runs (from ``entry``). Part of every store key."""
    return {"files": {Path(f).relative_to(out).as_posix(): file_digest(f) for f in setup.inputs(out)},
            "code": code_digest(plugin_sources, entry)}


def shard_episodes(episodes: int, shard: int, num_shards: int) -> list[int]:
    """Episodes of ``shard`` (every one for shard = -1)."""
    return list(range(episodes)) if shard < 0 else list(range(shard, episodes, num_shards))


def episode_file(store: Path, episode: int) -> Path:
    return Path(store) / f"episode_{episode:05d}.parquet"


def pending(store: Path, episodes: Iterable[int]) -> list[int]:
    return [e for e in episodes if not episode_file(store, e).is_file()]


def write_episode(store: Path, episode: int, rows: list[dict]) -> None:
    """Atomic: a killed writer leaves no file, so the episode reruns."""
    target = episode_file(store, episode)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.tmp-", dir=target.parent)
    os.close(fd)
    try:
        pd.DataFrame(rows).to_parquet(tmp, index=False, compression="zstd")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def read_episodes(store: Path, episodes: Iterable[int]) -> pd.DataFrame:
    return pd.concat([pd.read_parquet(episode_file(store, e)) for e in episodes], ignore_index=True)


_WORKER: dict = {}


def _init(job: Callable, context) -> None:
    _WORKER["job"], _WORKER["context"] = job, context


def _run(chunk: list[int]) -> int:
    _WORKER["job"](_WORKER["context"], chunk)
    return len(chunk)


def chunks(episodes: list[int], size: int, workers: int) -> list[list[int]]:
    """``episodes`` in consecutive chunks of at most ``size``, and at least one per worker when there are
    enough (a lockstep batch is one job; an episode's rows do not depend on its chunk)."""
    size = max(1, min(size, -(-len(episodes) // max(1, workers))))
    return [episodes[i:i + size] for i in range(0, len(episodes), size)]


def run_pending(job: Callable, context, episodes: list[int], workers: int, desc: str, batch: int = 1) -> None:
    """``job(context, chunk)`` for chunks of up to ``batch`` episodes (it writes their files), over ``workers``
    processes (spawned; 1 = in this process), with a progress bar over episodes."""
    bar = tqdm(total=len(episodes), desc=desc, unit="episode", dynamic_ncols=True)
    parts = chunks(episodes, batch, workers)
    try:
        if workers <= 1 or len(parts) <= 1:
            for c in parts:
                job(context, c)
                bar.update(len(c))
            return
        with ProcessPoolExecutor(min(workers, len(parts)), mp_context=mp.get_context("spawn"),
                                 initializer=_init, initargs=(job, context)) as pool:
            for f in as_completed([pool.submit(_run, c) for c in parts]):
                bar.update(f.result())
    finally:
        bar.close()
