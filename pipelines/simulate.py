"""Stage `simulate`: the random-motion trajectories of paper section 4 from the ground-truth plant.

Writes out_dir/sim/{trajectories.parquet, summary.json}, out_dir/robot/ffsr6.urdf and
out_dir/recordings/simulate/traj###.rrd.
"""
from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from ffsr import artifacts, data
from ffsr.config import ConfigError, DataGenSettings, PlantSettings, RecordSettings, RobotParams, StageSettings
from ffsr.datagen import generate
from ffsr.io import atomic_dirs, atomic_write_text, config_hash, write_json
from ffsr.record import Recorder, simulate_blueprint
from ffsr.robot import urdf_text
from pipelines._app import entry, launch, plain, settings

log = logging.getLogger(__name__)


def record_trajectory(path: Path, urdf: Path, df, momentum: np.ndarray, every: int, traj: int) -> None:
    """One trajectory: robot in 3-D every `every` steps, EE path, joint, torque and momentum series."""
    t = df["t"].to_numpy()
    q = df[data.BASE_POS + data.BASE_QUAT + data.THETA].to_numpy()
    with Recorder(path, "ffsr_simulate", simulate_blueprint(f"random-motion trajectory {traj}")) as r:
        r.log_robot(urdf, t[::every], q[::every])
        r.log_path("ee_path", t[::every], df[data.EE].to_numpy()[::every], (230, 120, 20))
        r.log_series("theta", t, df[data.THETA].to_numpy(), data.THETA)
        r.log_series("dtheta", t, df[data.DTHETA].to_numpy(), data.DTHETA)
        r.log_series("torque", t, df[data.TORQUE].to_numpy(), data.TORQUE)
        r.log_series("base_omega", t, df[data.BASE_OMEGA].to_numpy(), data.BASE_OMEGA)
        r.log_series("base_position", t, df[data.BASE_POS].to_numpy(), data.BASE_POS)
        r.log_series("momentum", t, momentum, ["linear_x", "linear_y", "linear_z",
                                               "angular_x", "angular_y", "angular_z"])


def run(cfg: DictConfig) -> dict:
    stage, robot, plant, gen, rec = settings(cfg, StageSettings, RobotParams, PlantSettings, DataGenSettings,
                                             RecordSettings)
    bad = [t for t in rec.trajectories if t >= gen.num_trajectories]
    if rec.enabled and bad:
        raise ConfigError(f"record.trajectories: {bad} not below sim.num_trajectories={gen.num_trajectories}")
    out = Path(stage.out_dir)
    log.info("simulating %d trajectories x %d steps (dt=%g s, %d RK4 substeps)", gen.num_trajectories,
             gen.steps, plant.dt, plant.substeps)
    t0 = time.perf_counter()
    result = generate(robot, plant, gen, stage.seed)
    wall = time.perf_counter() - t0   # logged, and in out_dir/timings/: never in a file a stage depends on
    sim_settings = plain(cfg, "sim")
    sim_settings["excitation"].pop("workers", None)   # how many processes ran it: not a setting of the data
    summary = dict(result.summary, seed=stage.seed,
                   config_hash=config_hash({"robot": plain(cfg, "robot"), "sim": sim_settings, "seed": stage.seed}))
    with atomic_dirs(artifacts.sim_dir(out), artifacts.robot_dir(out), artifacts.recordings_dir(out, "simulate")) as (sim_dir, robot_dir,
                                                                                             rec_dir):
        data.write_parquet(result.frame, sim_dir / artifacts.trajectories_path(out).name)
        urdf = robot_dir / artifacts.urdf_path(out, robot.name).name
        atomic_write_text(urdf, urdf_text(robot))
        if rec.enabled:
            for traj in rec.trajectories:
                rows = (result.frame.traj == traj).to_numpy()
                record_trajectory(rec_dir / f"traj{traj:03d}.rrd", urdf, result.frame[rows], result.momentum[rows],
                                  rec.every, traj)
        write_json(sim_dir / "summary.json", summary)
    log.info("momentum drift: linear %.2e N s, angular %.2e N m s; Jacobian floor %.2e m; %.1f s",
             summary["max_linear_momentum_Ns"], summary["max_angular_momentum_Nms"],
             summary["jacobian_floor_rmse_m"], wall)
    return summary


main = entry(run, "simulate")


if __name__ == "__main__":
    launch(main, "simulate")
