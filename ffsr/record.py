"""Rerun recordings: one ``RecordingStream`` per run, saved to a ``.rrd`` that ``rerun <file>`` opens in
the layout its blueprint gives (sent with every file, as rerun's own examples do).

Layout of a robot recording (timeline ``t``, seconds); ``<p>`` is empty, or the controller's name in a
comparison file that holds several robots:
  /<p>/ffsr6/...              the robot from our URDF (base box, links), posed by /<p>/transforms
  /<p>/transforms             base pose (world -> ``base``) and every joint (``base`` -> ``link1`` ...)
  /<p>/world/ee_path          EE positions as a line strip growing over time [m], world frame
  /<p>/world/ee_reference     the EE reference [m]; /<p>/world/target: the reference now, a marker
  /<p>/world/payload          a grasped payload (the capture scenario), a sphere
  /signals/<name>             time series (joint angles, rates, torques, momentum, losses, ...)
"""
from __future__ import annotations

import contextlib
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Iterator, Mapping, Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.urdf import UrdfTree

WORLD_FRAME = "tf#/"
EE_COLOR, REF_COLOR, TARGET_COLOR, PAYLOAD_COLOR = (230, 120, 20), (40, 40, 40), (220, 30, 30), (90, 110, 160)
# a camera that frames the robot, its base and the workspace of the cases (world frame, z up) [m]
EYE = rrb.EyeControls3D(position=[1.15, -0.95, 0.9], look_target=[0.25, 0.0, 0.25], eye_up=[0.0, 0.0, 1.0])
# one colour per robot of a comparison file (matplotlib's tab10), so its EE error is told apart at a glance
PALETTE = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
           (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))


@contextlib.contextmanager
def urdf_file(robot) -> Iterator[Path]:
    """The robot's URDF (``ffsr.robot.urdf_text``) in a temporary file: the recordings load its geometry."""
    from ffsr.robot import urdf_text

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{robot.name}.urdf"
        path.write_text(urdf_text(robot))
        yield path


def _prefixed(prefix: str, path: str) -> str:
    return f"{prefix}/{path}" if prefix else path


class Recorder:
    """Write one run to ``path``, laid out by ``blueprint``. Use as a context manager; the file is complete
    after exit."""

    def __init__(self, path: str | Path, app_id: str, blueprint: rrb.Blueprint | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(app_id)
        self.rec.save(str(self.path), default_blueprint=blueprint)

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()

    # -- robot ----------------------------------------------------------------------------------
    def log_robot(self, urdf_path: str | Path, t: np.ndarray, q: np.ndarray, prefix: str = "") -> None:
        """The robot in 3-D: URDF geometry once, then base pose and joint angles at times t [s].

        q : (T, 13) pinocchio configurations (base position [m], quaternion xyzw, angles [rad]).
        ``prefix`` puts the robot (entities and frames) under /<prefix>, so several share one file.
        """
        tree = UrdfTree.from_file_path(str(urdf_path), entity_path_prefix=prefix or None,
                                       frame_prefix=f"{prefix}/" if prefix else None)
        tree.log_urdf_to_recording(self.rec)
        times = rr.TimeColumn("t", duration=np.asarray(t, float))
        root = (tree.frame_prefix or "") + tree.root_link().name
        n = len(t)
        entity = _prefixed(prefix, "transforms")
        self.rec.send_columns(entity, indexes=[times], columns=rr.Transform3D.columns(
            translation=q[:, :3], quaternion=q[:, 3:7], parent_frame=[WORLD_FRAME + prefix] * n,
            child_frame=[root] * n))
        revolute = [j for j in tree.joints() if j.joint_type == "revolute"]
        for i, joint in enumerate(revolute):
            self.rec.send_columns(entity, indexes=[times],
                                  columns=joint.compute_transform_columns(q[:, 7 + i], clamp=False))

    def log_path(self, name: str, t: np.ndarray, points: np.ndarray, color: Sequence[int], prefix: str = "") -> None:
        """A 3-D point path under /<prefix>/world/<name> that grows with time (points (T, 3) [m], world)."""
        times = rr.TimeColumn("t", duration=np.asarray(t, float))
        entity = _prefixed(prefix, f"world/{name}")
        self.rec.send_columns(entity, indexes=[times],
                              columns=rr.Points3D.columns(positions=points).partition([1] * len(t)))
        self.rec.log(f"{entity}_full", rr.LineStrips3D([points], colors=[color], radii=0.003), static=True)

    def log_target(self, t: np.ndarray, points: np.ndarray, prefix: str = "") -> None:
        """The reference now, a large marker at /<prefix>/world/target (points (T, 3) [m], world)."""
        times = rr.TimeColumn("t", duration=np.asarray(t, float))
        entity = _prefixed(prefix, "world/target")
        self.rec.log(entity, rr.Points3D.from_fields(colors=[TARGET_COLOR], radii=0.02), static=True)
        self.rec.send_columns(entity, indexes=[times],
                              columns=rr.Points3D.columns(positions=points).partition([1] * len(t)))

    def log_payload(self, t: np.ndarray, points: np.ndarray, radius: float, prefix: str = "") -> None:
        """A payload sphere of ``radius`` [m] at /<prefix>/world/payload, at points (T, 3) [m, world]: at rest
        until the grasp, then moving with the EE."""
        times = rr.TimeColumn("t", duration=np.asarray(t, float))
        entity = _prefixed(prefix, "world/payload")
        self.rec.log(entity, rr.Ellipsoids3D.from_fields(half_sizes=[[radius] * 3], colors=[PAYLOAD_COLOR],
                                                         fill_mode="solid"), static=True)
        self.rec.send_columns(entity, indexes=[times],
                              columns=rr.Ellipsoids3D.columns(centers=points).partition([1] * len(t)))

    # -- signals --------------------------------------------------------------------------------
    def log_series(self, name: str, t: np.ndarray, values: np.ndarray,
                   labels: Sequence[str] | None = None, timeline: str = "t", colors=None) -> None:
        """Series under /signals/<name>: values (T,) or (T, k), one line per column.

        t is seconds on the ``t`` timeline, or integer steps on any other (sequence) timeline.
        """
        values = np.asarray(values, float)
        if values.ndim == 1:
            values = values[:, None]
        labels = list(labels) if labels is not None else [f"{name}[{i}]" for i in range(values.shape[1])]
        self.rec.log(f"signals/{name}", rr.SeriesLines(names=labels, colors=colors), static=True)
        index = (rr.TimeColumn("t", duration=np.asarray(t, float)) if timeline == "t"
                 else rr.TimeColumn(timeline, sequence=np.asarray(t, np.int64)))
        self.rec.send_columns(f"signals/{name}", indexes=[index], columns=rr.Scalars.columns(scalars=values))

    def log_limits(self, name: str, t: np.ndarray, limit: float) -> None:
        """+-limit as two grey lines over the run's time span (e.g. the torque box)."""
        span = np.array([t[0], t[-1]], float)
        self.log_series(name, span, np.array([[limit, -limit]] * 2), [f"+{limit:g}", f"-{limit:g}"],
                        colors=[(140, 140, 140), (140, 140, 140)])

    def log_episode(self, urdf_path: str | Path, res, every: int, torque_limit: float, prefix: str = "",
                    label: str = "", color: Sequence[int] | None = None) -> None:
        """A closed-loop ``EpisodeResult`` (robot 0): the robot in 3-D every ``every`` steps, the EE path, its
        reference and the target now; torques against their limits, EE error, base attitude and rate, and
        the controller time per step. With a ``prefix``, only the 3-D scene and the EE error are logged, the
        error at /signals/ee_error/<prefix> as ``label`` in ``color`` (a comparison file)."""
        t = res.t
        self.log_robot(urdf_path, t[::every], res.q[::every, 0], prefix)
        self.log_path("ee_path", t[::every], res.ee[::every, 0], EE_COLOR, prefix)
        self.log_path("ee_reference", t[::every], res.p_ref[::every, 0], REF_COLOR, prefix)
        self.log_target(t[::every], res.p_ref[::every, 0], prefix)
        error = np.linalg.norm(res.ee[:, 0] - res.p_ref[:, 0], axis=1)
        if prefix:
            self.log_series(f"ee_error/{prefix}", t, error, [label or prefix], colors=[color] if color else None)
            return
        self.log_series("ee_error", t, error, ["||e|| [m]"])
        self.log_series("torque/applied", t, res.u[:, 0], [f"u{j + 1}" for j in range(6)])
        self.log_limits("torque/limit", t, torque_limit)
        self.log_series("torque_commanded", t, res.u_cmd[:, 0], [f"u_cmd{j + 1}" for j in range(6)])
        self.log_series("base_quat", t, res.base_quat[:, 0], ["qx", "qy", "qz", "qw"])
        self.log_series("base_omega", t, res.base_omega[:, 0], ["wx", "wy", "wz"])
        self.log_series("controller_ms", t, 1e3 * res.controller_time[:, 0], ["controller step [ms]"])

    def log_adaptation(self, dt: float, learners: Mapping) -> None:
        """Per learner (``model``, ``jacobian``: ``ffsr.learn.adaptive.AdaptationCounts``): its prediction error
        at every step it saw, and at every published update the parameter change ||Theta - Theta_last||_F."""
        for name, counts in learners.items():
            if counts.errors:
                k, e = np.array(counts.errors, float).T
                self.log_series(f"adaptation/error/{name}", k * dt, e, [f"{name}: one-step prediction error"])
            if counts.changes:
                k, c = np.array(counts.changes, float).T
                self.log_series(f"adaptation/change/{name}", k * dt, c, [f"{name}: parameter change per update"])

    def log_rollout(self, t: np.ndarray, names: Sequence[str], truth: np.ndarray, ahead: np.ndarray,
                    open_loop: np.ndarray, steps: int) -> None:
        """Per state j (``names[j]``): truth, the ``steps``-ahead prediction and an open-loop rollout, (T, n)
        each, at /signals/rollout/<name> in black, orange and blue."""
        for j, name in enumerate(names):
            self.log_series(f"rollout/{name}", t, np.column_stack([truth[:, j], ahead[:, j], open_loop[:, j]]),
                            ["truth", f"{steps}-step-ahead", "open loop"],
                            colors=[(220, 220, 220), EE_COLOR, PALETTE[0]])

    def log_history(self, history: list[dict]) -> None:
        """Per-epoch train/val curves on the ``epoch`` timeline, one entity per metric."""
        for k in history_keys(history):
            rows = [r for r in history if k in r]
            color = PALETTE[0] if k.startswith("train") else PALETTE[1]   # train blue, val orange, in every plot
            self.log_series(k.replace("/", "_"), np.array([r["epoch"] for r in rows]), np.array([r[k] for r in rows]),
                            [k], timeline="epoch", colors=[color])


def history_keys(history: list[dict]) -> list[str]:
    return sorted({k for row in history for k in row if k != "epoch"})


# -- blueprints: what a user sees on opening the file --------------------------------------------

def _scene(name: str, origin: str = "/") -> rrb.Spatial3DView:
    return rrb.Spatial3DView(origin=origin, name=name, eye_controls=EYE)


def _series(name: str, origin: str, timeline: str = "t") -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(origin=origin, name=name)


def episode_blueprint(title: str) -> rrb.Blueprint:
    """The robot and its EE path beside the EE error, the torques against the limits, base attitude and
    rate, and the controller time."""
    plots = rrb.Vertical(_series("EE error [m]", "/signals/ee_error"),
                         _series("joint torque [N m] (applied, limits)", "/signals/torque"),
                         rrb.Horizontal(_series("base attitude (quaternion)", "/signals/base_quat"),
                                        _series("base rate [rad/s], world", "/signals/base_omega")),
                         _series("controller step [ms]", "/signals/controller_ms"),
                         row_shares=[3, 3, 2, 2])
    return rrb.Blueprint(rrb.Horizontal(_scene(title), plots, column_shares=[3, 2]), collapse_panels=True)


def adaptation_blueprint(title: str) -> rrb.Blueprint:
    """An episode's layout with the learners beside it: the one-step prediction errors and each published
    update's parameter change."""
    plots = rrb.Vertical(_series("EE error [m]", "/signals/ee_error"),
                         _series("joint torque [N m] (applied, limits)", "/signals/torque"),
                         _series("learners: one-step prediction error", "/signals/adaptation/error"),
                         _series("learners: parameter change per published update", "/signals/adaptation/change"),
                         _series("controller step [ms]", "/signals/controller_ms"),
                         row_shares=[3, 2, 3, 2, 2])
    return rrb.Blueprint(rrb.Horizontal(_scene(title), plots, column_shares=[3, 2]), collapse_panels=True)


def simulate_blueprint(title: str) -> rrb.Blueprint:
    """The robot beside its joint angles, rates, torques and the total momentum (which must stay zero)."""
    plots = rrb.Vertical(_series("joint angles [rad]", "/signals/theta"),
                         _series("joint rates [rad/s]", "/signals/dtheta"),
                         _series("joint torque [N m]", "/signals/torque"),
                         _series("momentum [N s, N m s] (zero)", "/signals/momentum"))
    return rrb.Blueprint(rrb.Horizontal(_scene(title), plots, column_shares=[3, 2]), collapse_panels=True)


def training_blueprint(history: list[dict]) -> rrb.Blueprint:
    """Loss curves on the epoch timeline (made the active one), one plot per metric with train and val together."""
    metrics = sorted({k.split("/", 1)[1] for k in history_keys(history) if "/" in k})
    views = [rrb.TimeSeriesView(name=f"{m} (train, val) per epoch", origin="/signals",
                                contents=[f"/signals/{split}_{m}" for split in ("train", "val")])
             for m in metrics]
    return rrb.Blueprint(rrb.Grid(*views), rrb.TimePanel(timeline="epoch", state="collapsed"),
                         rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"))


def rollout_blueprint(titles: Mapping[str, str], steps: int) -> rrb.Blueprint:
    """The learned model's predictions on a test trajectory: one plot per state (``titles``: entity under
    /signals/rollout -> title with its unit), the truth, the ``steps``-ahead prediction and one open-loop
    rollout in each."""
    views = [_series(f"{title}: truth, {steps}-step-ahead, open loop", f"/signals/rollout/{n}")
             for n, title in titles.items()]
    return rrb.Blueprint(rrb.Grid(*views, grid_columns=2), collapse_panels=True)


def comparison_blueprint(names: Mapping[str, str]) -> rrb.Blueprint:
    """One 3-D view per controller (``names``: entity prefix -> label), the target marked in each, and their
    EE errors overlaid in one plot: one timeline scrubs them all."""
    scenes = rrb.Grid(*[_scene(label, f"/{prefix}") for prefix, label in names.items()])
    return rrb.Blueprint(rrb.Horizontal(scenes, _series("EE error [m], every controller", "/signals/ee_error"),
                                        column_shares=[3, 2]), collapse_panels=True)


# -- reading a file back (tests, and a user's check) -----------------------------------------------

def _chunks(path: str | Path, kind: str):
    import rerun.chunk as rc

    reader = rc.RrdReader(str(path))
    stores = reader.blueprints() if kind == "blueprint" else reader.recordings()
    for store in stores:
        yield from reader.stream(store=store).to_chunks()


def entity_paths(path: str | Path) -> set[str]:
    """Entity paths present in a recording's data."""
    return {ch.entity_path for ch in _chunks(path, "recording")}


def blueprint_views(path: str | Path) -> list[tuple[str, str, str]]:
    """The views of the blueprint stored in a recording: (kind, name, origin), e.g. ("3D", "TFO-MPC", "/tfo_mpc")."""
    views = []
    for ch in _chunks(path, "blueprint"):
        if ch.entity_path.startswith("/view/") and ch.entity_path.count("/") == 2:
            d = ch.to_record_batch().to_pydict()
            views.append((d["ViewBlueprint:class_identifier"][0][0], d["ViewBlueprint:display_name"][0][0],
                          d["ViewBlueprint:space_origin"][0][0]))
    return sorted(views)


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
