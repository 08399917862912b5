"""Atomic outputs: a stage writes into a hidden staging folder and renames it into place at the end,
so an interrupted or failed run leaves the previous output (or nothing), never a partial one."""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterator


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_DIR_MODE = 0o777 & ~_umask()
_FILE_MODE = 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_dirs(*targets: str | os.PathLike) -> Iterator[list[Path]]:
    """Yield one empty staging folder per target; on success each replaces its target whole, on any
    error (in the body, or during the renames that commit them) all are removed and every target is left
    as it was. A target is renamed aside, never deleted, until every new one is in place."""
    targets = [Path(t) for t in targets]
    stages = []
    try:
        for target in targets:
            target.parent.mkdir(parents=True, exist_ok=True)
            stages.append(Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent)))
            os.chmod(stages[-1], _DIR_MODE)  # mkdtemp makes 0700
        yield stages
    except BaseException:
        for stage in stages:
            shutil.rmtree(stage, ignore_errors=True)
        raise
    moved: list[tuple[Path, Path | None, bool]] = []   # (target, its old version aside, new one in place)
    try:
        for target, stage in zip(targets, stages):
            old = target.parent / f".{target.name}.old-{os.getpid()}" if target.exists() else None
            if old is not None:
                os.replace(target, old)
            moved.append((target, old, False))
            os.replace(stage, target)
            moved[-1] = (target, old, True)
    except BaseException:
        for target, old, placed in reversed(moved):   # put every old version back
            if placed:
                shutil.rmtree(target, ignore_errors=True)
            if old is not None:
                os.replace(old, target)
        for stage in stages:
            shutil.rmtree(stage, ignore_errors=True)
        raise
    for _, old, _ in moved:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def atomic_dir(target: str | os.PathLike) -> Iterator[Path]:
    """Single-target form of :func:`atomic_dirs`."""
    with atomic_dirs(target) as (stage,):
        yield stage


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write a single file atomically (temp file in the same folder + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.chmod(tmp, _FILE_MODE)  # mkstemp makes 0600
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_json(path: str | os.PathLike, obj: Any) -> None:
    Path(path).write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n")


def config_hash(obj: Any) -> str:
    """Stable short hash of a JSON-able config."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


class MissingInputError(FileNotFoundError):
    """An upstream stage's output is missing."""


class InputDataError(ValueError):
    """An upstream file exists but cannot be used (corrupt, wrong schema)."""


def require_file(path: str | os.PathLike, producer: str) -> Path:
    """Return ``path`` or raise :class:`MissingInputError` naming the stage that writes it."""
    path = Path(path)
    if not path.is_file():
        raise MissingInputError(f"missing input {path} (run the `{producer}` stage first)")
    return path
