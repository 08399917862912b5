"""Helpers for stage tests: compose the real configs, run a stage in-process or as a CLI."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

ROOT = Path(__file__).resolve().parent.parent
CONF = ROOT / "conf"
TINY_SIM = ["sim.num_trajectories=4", "sim.steps=120", "sim.excitation.batch=2",
            "sim.excitation.workers=1", "record.every=10"]


def compose_stage(name: str, out_dir: Path, overrides=()):
    GlobalHydra.instance().clear()
    with initialize_config_dir(str(CONF), version_base=None):
        return compose(name, overrides=[f"out_dir={out_dir}", *overrides])


def run_cli(module: str, *args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = dict(os.environ, RERUN_ANALYTICS="off", HYDRA_FULL_ERROR="0")
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, capture_output=True, text=True,
                          env=env, timeout=600)
