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


def episode_code(plugin_sources: Iterable[Path] = ()) -> set[Path]:
    """The source files one episode runs: every module ffsr/mc/episodes.py imports (the loop, the plant, the
    registered controllers and models, the metrics), and the plug-in modules with what they import."""
    files = provenance.import_closure([EPISODE_CODE], ("ffsr",))
    for src in plugin_sources:
        files |= provenance.import_closure([src], ("ffsr", provenance.top_package(src) or "ffsr"))
    return files


def code_digest(plugin_sources: Iterable[Path] = ()) -> str:
    """Hash of :func:`episode_code`: a change of what an episode runs invalidates stored episodes."""
    return provenance.digest(episode_code(plugin_sources))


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


def _run(episode: int) -> int:
    _WORKER["job"](_WORKER["context"], episode)
    return episode


def run_pending(job: Callable, context, episodes: list[int], workers: int, desc: str) -> None:
    """``job(context, episode)`` for each episode (it writes its own file), over ``workers`` processes
    (spawned; 1 = in this process), with a progress bar over episodes."""
    bar = tqdm(total=len(episodes), desc=desc, unit="episode", dynamic_ncols=True)
    try:
        if workers <= 1 or len(episodes) <= 1:
            for e in episodes:
                job(context, e)
                bar.update()
            return
        with ProcessPoolExecutor(min(workers, len(episodes)), mp_context=mp.get_context("spawn"),
                                 initializer=_init, initargs=(job, context)) as pool:
            for f in as_completed([pool.submit(_run, e) for e in episodes]):
                f.result()
                bar.update()
    finally:
        bar.close()
