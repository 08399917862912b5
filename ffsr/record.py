"""Rerun recordings: one ``RecordingStream`` per run, saved to a ``.rrd`` that ``rerun <file>`` opens.

Layout of a robot recording (timeline ``t``, seconds):
  /ffsr6/...                 the robot from our URDF (base box, links), posed by /transforms
  /transforms                base pose (world -> ``base``) and every joint (``base`` -> ``link1`` ...)
  /world/ee_path             EE positions as a line strip growing over time [m], world frame
  /world/ee_reference        optional EE reference [m]
  /signals/<name>            time series (joint angles, rates, torques, momentum, losses, ...)
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from typing import Sequence

import numpy as np
import rerun as rr
from rerun.urdf import UrdfTree

WORLD_FRAME = "tf#/"


class Recorder:
    """Write one run to ``path``. Use as a context manager; the file is complete after exit."""

    def __init__(self, path: str | Path, app_id: str):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(app_id)
        self.rec.save(str(self.path))

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()

    # -- robot ----------------------------------------------------------------------------------
    def log_robot(self, urdf_path: str | Path, t: np.ndarray, q: np.ndarray) -> None:
        """The robot in 3-D: URDF geometry once, then base pose and joint angles at times t [s].

        q : (T, 13) pinocchio configurations (base position [m], quaternion xyzw, angles [rad]).
        """
        self.rec.log_file_from_path(str(urdf_path), static=True)
        tree = UrdfTree.from_file_path(str(urdf_path))
        times = rr.TimeColumn("t", duration=np.asarray(t, float))
        root = tree.root_link().name
        n = len(t)
        self.rec.send_columns("transforms", indexes=[times], columns=rr.Transform3D.columns(
            translation=q[:, :3], quaternion=q[:, 3:7], parent_frame=[WORLD_FRAME] * n,
            child_frame=[root] * n))
        revolute = [j for j in tree.joints() if j.joint_type == "revolute"]
        for i, joint in enumerate(revolute):
            self.rec.send_columns("transforms", indexes=[times],
                                  columns=joint.compute_transform_columns(q[:, 7 + i], clamp=False))

    def log_path(self, name: str, t: np.ndarray, points: np.ndarray, color: Sequence[int]) -> None:
        """A 3-D point path under /world/<name> that grows with time (points (T, 3) [m], world)."""
        times = rr.TimeColumn("t", duration=np.asarray(t, float))
        self.rec.send_columns(f"world/{name}", indexes=[times],
                              columns=rr.Points3D.columns(positions=points).partition([1] * len(t)))
        strip = rr.LineStrips3D([points], colors=[color], radii=0.003)
        self.rec.log(f"world/{name}_full", strip, static=True)

    # -- signals --------------------------------------------------------------------------------
    def log_series(self, name: str, t: np.ndarray, values: np.ndarray,
                   labels: Sequence[str] | None = None, timeline: str = "t") -> None:
        """Series under /signals/<name>: values (T,) or (T, k), one line per column.

        t is seconds on the ``t`` timeline, or integer steps on any other (sequence) timeline.
        """
        values = np.asarray(values, float)
        if values.ndim == 1:
            values = values[:, None]
        labels = list(labels) if labels is not None else [f"{name}[{i}]" for i in range(values.shape[1])]
        self.rec.log(f"signals/{name}", rr.SeriesLines(names=labels), static=True)
        index = (rr.TimeColumn("t", duration=np.asarray(t, float)) if timeline == "t"
                 else rr.TimeColumn(timeline, sequence=np.asarray(t, np.int64)))
        self.rec.send_columns(f"signals/{name}", indexes=[index], columns=rr.Scalars.columns(scalars=values))

    def log_episode(self, urdf_path: str | Path, res, every: int) -> None:
        """A closed-loop ``EpisodeResult`` (robot 0): the robot in 3-D every ``every`` steps, the EE path and
        its reference, torques, EE error, base attitude and rate, and the controller time per step."""
        t = res.t
        self.log_robot(urdf_path, t[::every], res.q[::every, 0])
        self.log_path("ee_path", t[::every], res.ee[::every, 0], (230, 120, 20))
        self.log_path("ee_reference", t[::every], res.p_ref[::every, 0], (40, 40, 40))
        self.log_series("torque", t, res.u[:, 0], [f"u{j + 1}" for j in range(6)])
        self.log_series("torque_commanded", t, res.u_cmd[:, 0], [f"u_cmd{j + 1}" for j in range(6)])
        self.log_series("ee_error", t, np.linalg.norm(res.ee[:, 0] - res.p_ref[:, 0], axis=1), ["||e|| [m]"])
        self.log_series("base_quat", t, res.base_quat[:, 0], ["qx", "qy", "qz", "qw"])
        self.log_series("base_omega", t, res.base_omega[:, 0], ["wx", "wy", "wz"])
        self.log_series("controller_ms", t, 1e3 * res.controller_time, ["controller step [ms]"])

    def log_history(self, history: list[dict]) -> None:
        """Per-epoch train/val curves on the ``epoch`` timeline, one entity per metric."""
        keys = sorted({k for row in history for k in row if k != "epoch"})
        for k in keys:
            rows = [r for r in history if k in r]
            self.log_series(k.replace("/", "_"), np.array([r["epoch"] for r in rows]), np.array([r[k] for r in rows]),
                            [k], timeline="epoch")


def rerun_cli() -> str | None:
    """Path of the ``rerun`` command-line tool: beside this Python first (a venv that is not activated
    keeps it there), then on PATH."""
    beside = Path(sys.executable).parent / "rerun"
    if beside.is_file():
        return str(beside)
    return shutil.which("rerun")


def verify(path: str | Path) -> None:
    """Raise RuntimeError unless ``rerun rrd verify`` accepts the file."""
    cli = rerun_cli()
    if cli is None:
        raise RuntimeError("the rerun CLI is not installed")
    res = subprocess.run([cli, "rrd", "verify", str(path)], capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"rerun rrd verify {path} failed: {res.stderr.strip()}")


def entity_paths(path: str | Path) -> set[str]:
    """Entity paths present in a recording (parsed from ``rerun rrd print``)."""
    cli = rerun_cli()
    if cli is None:
        raise RuntimeError("the rerun CLI is not installed")
    res = subprocess.run([cli, "rrd", "print", str(path)], capture_output=True, text=True,
                         check=True)
    out = set()
    for line in res.stdout.splitlines():
        if line.startswith("Chunk(") and " - /" in line:
            out.add(line.split(" - ")[1].strip())
    return out
