"""Helpers for tests: compose the real configs (defaults live only in conf/), run a stage as a CLI."""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

from ffsr.config import load

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"
# wall-clock columns: they differ between runs by design and are left out of every equality check
CLOCK = ("wall_s", "solve_ms_mean", "solve_ms_p99", "solve_ms_max", "controller_time_s", "wall_s_per_simulated_s")
TINY_SIM = ["sim.num_trajectories=4", "sim.steps=120", "sim.excitation.batch=2",
            "sim.excitation.workers=1", "record.every=10"]


def compose_config(name: str, overrides=()):
    GlobalHydra.instance().clear()
    with initialize_config_dir(str(CONF), version_base=None):
        return compose(name, overrides=list(overrides))


def compose_stage(name: str, out_dir: Path, overrides=()):
    return compose_config(name, [f"out_dir={out_dir}", *overrides])


def group(cls, stage: str = "simulate", overrides=()):
    """Settings ``cls`` as the stage ``stage`` composes them from conf/ (with Hydra overrides)."""
    cfg = compose_config(stage, overrides)
    node = OmegaConf.select(cfg, cls.KEY) if cls.KEY else cfg
    return load(cls, OmegaConf.to_container(node, resolve=True))


def run_cli(module: str, *args: str, cwd: Path = ROOT, env: dict | None = None,
            prefix: list[str] | None = None) -> subprocess.CompletedProcess:
    """``python -m module args`` in a fresh process (behind ``prefix``, e.g. an emulator); ``env`` on top of this one's
    environment without the kernel pins it inherited (``ffsr.kernels.PINNED``: the stage pins them again itself,
    unless FFSR_KERNELS=native)."""
    from ffsr.kernels import PINNED
    env = {k: v for k, v in os.environ.items() if k not in PINNED} | {"RERUN_ANALYTICS": "off", "HYDRA_FULL_ERROR": "0"} | (env or {})
    return subprocess.run([*(prefix or []), sys.executable, "-m", module, *args], cwd=cwd, capture_output=True,
                          text=True, env=env, timeout=1800)


def run_stage(module: str, *args: str) -> tuple[int, str]:
    """What ``python -m <module> <args>`` does, in this process (no interpreter start-up): the preflight
    check, the composed config, ``stage_main``. Returns (exit status, stderr). An uncaught exception is
    not caught here: a traceback fails the test."""
    import contextlib
    import importlib
    import io

    from pipelines._app import preflight, stage_main

    name = module.rsplit(".", 1)[-1]   # every stage's primary config is named after its module
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            cfg = preflight(name, list(args))   # the stage's config, composed once
            stage_main(importlib.import_module(module).run, cfg if cfg is not None else compose_config(name, args))
            code = 0
        except SystemExit as e:
            code = e.code
    return code, err.getvalue()


def tree_digest(path) -> str:
    """One hash of every file's relative path and bytes under ``path``."""
    import hashlib

    h = hashlib.sha256()
    for p in sorted(Path(path).rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(path)).encode() + p.read_bytes())
    return h.hexdigest()


def inputs_only(out, target, parts=("models", "dataset")) -> Path:
    """A fresh out_dir ``target`` holding copies of ``parts`` of ``out`` (no stored episodes, no outputs)."""
    import shutil

    for part in parts:
        shutil.copytree(Path(out) / part, Path(target) / part)
    return Path(target)


def sentences(text: str) -> list[str]:
    """The prose sentences of a markdown page (tables, figures, headings and code left out)."""
    out = []
    for line in text.splitlines():
        if line.strip() and not line.lstrip().startswith(("|", "!", "#", "```")):
            out += re.split(r"(?<=[.;:?])\s+(?=[A-Z*\"`])", line.lstrip("- "))
    return out


def long_sentences(text: str, words: int = 45) -> list[str]:
    """The sentences of ``text`` over ``words`` words (the report's limit)."""
    return [s for s in sentences(text) if len(s.split()) > words]


def whole_report(out) -> str:
    """The report's front page and every section's page, as one text."""
    from ffsr import artifacts

    pages = sorted(artifacts.report_pages_dir(out).glob("*.md"))
    return "\n".join([artifacts.report_path(out).read_text(), *(p.read_text() for p in pages)])
