"""Reliability guarantees (README, "Guarantees"): bad input anywhere is one line that names the key and
leaves every output byte as it was; the physics guards hold over random configurations and scalings."""
import json
import shutil

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ffsr.control.registry import BUILTIN
from ffsr.robot import build_model, ee_position, generalized_jacobian, neutral
from ffsr.sim import RobotVariation, Simulator, plant_robot
from tests.conftest import TINY_ADAPT, TINY_CAPTURE, TINY_CASE, TINY_DEN, TINY_DKN, TINY_MAP, TINY_MC
from tests.stage_utils import CLOCK, inputs_only, run_stage, tree_digest

# Every bad input, once, per stage: (stage, overrides, how the one line starts). "{tmp}" is a scratch folder
# outside out_dir; "{plugins}" the example plug-ins' search path (hydra.searchpath=[file://examples/conf]).
BAD_INPUTS = [
    # simulate: ranges, shapes, types, non-finite numbers, seeds, the robot's physics
    ("simulate", ["sim.dt=0"], "error: sim.dt: must lie in (0, inf) [s]"),
    ("simulate", ["sim.dt=-0.01"], "error: sim.dt: must lie in (0, inf) [s]"),
    ("simulate", ["sim.substeps=0"], "error: sim.substeps: must lie in [1, inf)"),
    ("simulate", ["sim.substeps=2.5"], "error: sim.substeps: expected an integer in [1, inf), got 2.5"),
    ("simulate", ["sim.steps=1"], "error: sim.steps: must lie in [2, inf)"),
    ("simulate", ["sim.num_trajectories=0"], "error: sim.num_trajectories: must lie in [1, inf)"),
    ("simulate", ["sim.torque_limit=0"], "error: sim.torque_limit: must lie in (0, inf) [N m]"),
    ("simulate", ["sim.torque_limit=nan"], "error: sim.torque_limit: must be finite"),
    ("simulate", ["sim.theta0=[0,0]"], "error: sim.theta0: expected shape (6,)"),
    ("simulate", ["sim.excitation.theta_range=[1,1,1]"], "error: sim.excitation.theta_range: expected shape (6,)"),
    ("simulate", ["sim.excitation.redraw_interval=0"], "error: sim.excitation.redraw_interval: must lie in (0, inf)"),
    ("simulate", ["sim.mismatch.mass_scale=-1"], "error: sim.mismatch.mass_scale: must lie in (0, inf)"),
    ("simulate", ["sim.disturbance.enabled=3"], "error: sim.disturbance.enabled: expected true or false"),
    ("simulate", ["sim.disturbance.amplitude=-0.01"], "error: sim.disturbance.amplitude: must lie in [0, inf) [N m]"),
    ("simulate", ["record.trajectories=[0,-1]"], "error: record.trajectories[1]: must lie in [0, inf)"),
    ("simulate", ["record.trajectories=[30]"], "error: record.trajectories: [30] not below sim.num_trajectories"),
    ("simulate", ["robot.base.mass=-40"], "error: robot.base.mass: must lie in (0, inf) [kg]"),
    ("simulate", ["robot.base.mass=inf"], "error: robot.base.mass: must be finite"),
    ("simulate", ["robot.links.mass=[1,1,1,1,1,nan]"], "error: robot.links.mass: must be finite"),
    ("simulate", ["robot.links.mass=[1,1,1]"], "error: robot.links.mass: expected shape (6,)"),
    ("simulate", ["robot.base.inertia=[1,1,5,0,0,0]"], "error: robot.base.inertia: principal moments"),
    ("simulate", ["seed=abc"], "error: seed: expected an integer in [0, inf), got 'abc'"),
    ("simulate", ["seed=1.5"], "error: seed: expected an integer in [0, inf), got 1.5"),
    ("simulate", ["seed=-1"], "error: seed: must lie in [0, inf)"),
    ("simulate", ["sim.excitation.workers=1", "sim.velocity_loop.time_constant=0.015"], "error: sim.velocity_loop.time_constant: must be >= 2 sim.dt"),
    # dataset: the split, a user's parquet, a missing or corrupt upstream
    ("dataset", ["dataset.val_fraction=1.2"], "error: dataset.val_fraction: must lie in [0, 1)"),
    ("dataset", ["dataset.val_fraction=0.5", "dataset.test_fraction=0.5"], "error: dataset.val_fraction + dataset.test_fraction"),
    ("dataset", ["dataset.split=random"], "error: dataset.split: must be one of trajectory, window"),
    ("dataset", ["dataset.window=1"], "error: dataset.window: must lie in [2, inf)"),
    ("dataset", ["dataset.source={tmp}/none.parquet"], "error: dataset.source: no such file"),
    ("dataset", ["dataset.source={tmp}/empty.parquet"], "error: {tmp}/empty.parquet: no rows"),
    ("dataset", ["dataset.source={tmp}/schema.parquet"], "error: {tmp}/schema.parquet: missing columns ['u3']"),
    ("dataset", ["out_dir={tmp}/empty_out"], "error: missing input {tmp}/empty_out/sim/trajectories.parquet (run the `simulate` stage first)"),
    ("dataset", ["out_dir={tmp}/corrupt"], "error: {tmp}/corrupt/sim/trajectories.parquet: "),
    # training
    ("train_den", [*TINY_DEN, "den.hidden_layers=0"], "error: den.hidden_layers: must lie in [1, inf)"),
    ("train_den", [*TINY_DEN, "den.lr=0"], "error: den.lr: must lie in (0, inf)"),
    ("train_den", [*TINY_DEN, "den.batch_size=0"], "error: den.batch_size: must lie in [1, inf)"),
    ("train_den", [*TINY_DEN, "den.max_epochs=-3"], "error: den.max_epochs: must lie in [1, inf)"),
    ("train_dkn", [*TINY_DKN, "dkn.d=11"], "error: dkn.d: must lie in [12, inf)"),
    ("train_dkn", [*TINY_DKN, "dkn.d=12"], "error: dkn.objective: d = 12 has no lifted term; use dkn.objective=state"),
    ("train_dkn", [*TINY_DKN, "dkn.horizon=0"], "error: dkn.horizon: must lie in [1, inf)"),
    ("train_dkn", [*TINY_DKN, "dkn.alpha1=-1"], "error: dkn.alpha1: must lie in [0, inf)"),
    ("train_dkn", ["dkn.d=16", "mode=evaluate", "out_dir={tmp}/truncated"], "error: {tmp}/truncated/models/dkn_d16/model.ckpt: not a readable checkpoint"),
    ("train_dkn", [*TINY_DKN, "dkn.objective=foo"], "error: dkn.objective: must be one of paper, state, relative, got 'foo'"),
    ("train_dkn", [*TINY_DKN, "dkn.activation=gelu"], "error: dkn.activation: must be one of relu, silu, tanh"),
    ("train_dkn", [*TINY_DKN, "dkn.horizon=6000"], "error: dkn.horizon: 6000 steps do not fit in the train split's trajectories"),
    ("train_dkn", [*TINY_DKN, "dkn=multistep", "dkn.tag=''"], "error: dkn.tag: a DKN other than the paper's needs a name"),
    # the prediction stage: the models, the horizons, a model file of the wrong kind
    ("prediction", ["prediction.models=[nope]"], "error: prediction.models[0]: unknown model 'nope'"),
    ("prediction", ["prediction.models=[edmdc_poly0]"], "error: prediction.models[0]: unknown model 'edmdc_poly0'"),
    ("prediction", ["prediction.models=[den_l3]"], "error: prediction.models[0]: den_l3 is a jacobian model"),
    ("prediction", ["prediction.horizons=[0]"], "error: prediction.horizons[0]: must lie in [1, inf)"),
    ("prediction", ["prediction.models=[linear]", "prediction.horizons=[10,5000]"], "error: prediction.horizons: 5000 steps do not fit in the test split's trajectories"),
    ("prediction", ["prediction.split=train"], "error: prediction.split: must be one of test, val"),
    ("prediction", ["prediction.models=[dkn_d16]", "out_dir={tmp}/wrong_kind"], "error: {tmp}/wrong_kind/models/dkn_d16/dkn.npz: a DEN export, not a DKN one"),
    # the case stages: controller values, the case, the models, the plug-ins, renamed keys
    ("control_case1", [*TINY_CASE, "controller.alpha=0"], "error: controller.alpha: must lie in (0, inf)"),
    ("control_case1", [*TINY_CASE, "controller.lam=1"], "error: controller.lam: must lie in (0, 1)"),
    ("control_case1", [*TINY_CASE, "controller.lam=0"], "error: controller.lam: must lie in (0, 1)"),
    ("control_case1", [*TINY_CASE, "controller.horizon=0"], "error: controller.horizon: must lie in [1, inf)"),
    ("control_case1", [*TINY_CASE, "controller.gl_memory=0"], "error: controller.gl_memory: must lie in [1, inf)"),
    ("control_case1", [*TINY_CASE, "controller.R=[0,0,0,0,0,0]"], "error: controller.R: must lie in (0, inf)"),
    ("control_case1", [*TINY_CASE, "controller.Qz=[1,2]"], "error: controller.Qz: expected shape (12,)"),
    ("control_case1", [*TINY_CASE, "controller.Qz=[1,1,1,1,1,1,1,1,1,1,1,-1]"], "error: controller.Qz: must lie in [0, inf)"),
    ("control_case1", [*TINY_CASE, "controller.qp_solver=cvx"], "error: controller.qp_solver: must be one of osqp, daqp"),
    ("control_case1", [*TINY_CASE, "controller.methods=[tfo_mpc,pid]"], f"error: controller.methods[1]: unknown controller 'pid' (choose: {', '.join(s.name for s in BUILTIN)})"),
    ("control_case1", [*TINY_CASE, "controller.methods=[]"], "error: controller.methods: need at least one controller"),
    ("control_case1", [*TINY_CASE, "controller=foo"], "error: controller: unknown option 'foo'"),
    ("control_case1", [*TINY_CASE, 'readings.gains=["nobody:dk_form=discrete"]'],
     "error: readings.gains[0]: 'nobody' is not among the controllers"),
    ("control_case1", [*TINY_CASE, 'readings.gains=["dk_fosmc:no_such_key=1"]'], "error: readings.gains[0]: "),
    ("control_case1", [*TINY_CASE, "readings.models=[dkn_d99]"], "error: missing input {out}/models/dkn_d99/dkn.npz"),
    ("paper_scale", ["scale.cases=[3]"], "error: scale.cases: the paper's cases are 1 (Table 5) and 2 (Table 6)"),
    ("paper_scale", ["scale.grid=[2.0,1.0]"], "error: scale.grid: at least two starts s >= 1, ascending"),
    ("control_case1", [*TINY_CASE, "controller.model=dkn_x"], "error: controller.model: unknown model 'dkn_x' (choose: dkn_d<d>[_<tag>], edmdc_poly<k>|edmdc_rbf<n>, den_l<l>, <model>+position|rate:<model>, linear, nominal_input, nominal_jacobian)"),
    ("control_case1", [*TINY_CASE, "controller.model=den_l3"], "error: controller.model: den_l3 is a jacobian model; a lifted model is needed here"),
    ("control_case1", [*TINY_CASE, "controller.model=dkn_d99"], "error: missing input {out}/models/dkn_d99/dkn.npz (run the `train_dkn dkn.d=99` stage first)"),
    ("control_case1", [*TINY_CASE, "out_dir={tmp}/wrong_kind"], "error: {tmp}/wrong_kind/models/dkn_d16/dkn.npz: a DEN export, not a DKN one"),
    ("control_case1", [*TINY_CASE, "controller.jacobian=den_l7"], "error: missing input {out}/models/den_l7/den.npz (run the `train_den den.hidden_layers=7` stage first)"),
    ("control_case1", [*TINY_CASE, "controller.dkn_d=16"], "error: controller.dkn_d: renamed; use controller.model (e.g. controller.model=dkn_d30)"),
    ("control_case1", [*TINY_CASE, "controller.den_layers=3"], "error: controller.den_layers: renamed; use controller.jacobian"),
    ("control_case1", [*TINY_CASE, "controller.gain=3"], "error: controller.gain: unknown key for this stage"),
    ("control_case1", [*TINY_CASE, "plugins=nope"], "error: plugins: unknown option 'nope'"),
    ("control_case1", [*TINY_CASE, "+plugins.x._target_=nowhere.spec"], "error: plugins.x._target_: cannot import 'nowhere.spec'"),
    ("control_case1", [*TINY_CASE, "+plugins.tfo_mpc._target_=examples.lqr.spec"], "error: plugins.tfo_mpc: a built-in controller or model has that name"),
    ("control_case1", [*TINY_CASE, "+plugins.x._target_=ffsr.robot.total_mass"], "error: plugins.x: total_mass() got an unexpected keyword argument 'name'"),
    ("control_case1", [*TINY_CASE, "{plugins}", "plugins.lqr.r=0"], "error: plugins.lqr.r: must lie in (0, inf), got 0"),
    ("control_case1", [*TINY_CASE, "{plugins}", "+plugins.lqr.gain=2"], "error: plugins.lqr.gain: unknown key (allowed: horizon, q_rate, q_theta, r)"),
    ("control_case1", [*TINY_CASE, "{plugins}", "plugins.lqr.horizon=2.5"], "error: plugins.lqr.horizon: expected an integer in [1, inf), got 2.5"),
    ("control_case1", [*TINY_CASE, "case=case9"], "error: case: unknown option 'case9'"),
    ("control_case1", [*TINY_CASE, "case.target=[1,2]"], "error: case.target: expected shape (3,)"),
    ("control_case1", [*TINY_CASE, "case.target=[0.5,nan,0.5]"], "error: case.target: must be finite"),
    ("control_case1", [*TINY_CASE, "case.target=[3.0,0.0,0.5]"], "error: case.target: the reference comes"),
    ("control_case1", [*TINY_CASE, "case.duration=0"], "error: case.duration: must lie in (0, inf) [s]"),
    # the Monte Carlo study
    ("monte_carlo", [*TINY_MC, "mc.shard=7"], "error: mc.shard: must lie in [-1, 3]"),
    ("monte_carlo", [*TINY_MC, "mc.episodes=0"], "error: mc.episodes: must lie in [1, inf)"),
    ("monte_carlo", [*TINY_MC, "mc.duration=-1"], "error: mc.duration: must lie in (0, inf) [s]"),
    ("monte_carlo", [*TINY_MC, "mc.success_window=5"], "error: mc.success_window: must lie in (0, 0.5] [s] (mc.duration)"),
    ("monte_carlo", [*TINY_MC, "mc.ablation.episodes=9"], "error: mc.ablation.episodes: must lie in [0, 4]"),
    ("monte_carlo", [*TINY_MC, "mc.draws.mass_spread=1"], "error: mc.draws.mass_spread: must lie in [0, 1)"),
    ("monte_carlo", [*TINY_MC, "mc.draws.disturbance_amplitude=[0.02,0.01]"], "error: mc.draws.disturbance_amplitude: expected [low, high]"),
    ("monte_carlo", [*TINY_MC, "mc.targets.sigma_min=9"], "error: mc.targets: no circle reference in 1000 tries had sigma_min(J_g) >= 9 m/rad"),
    ("monte_carlo", [*TINY_MC, "mc.confidence=1"], "error: mc.confidence: must lie in (0, 1)"),
    ("monte_carlo", [*TINY_MC, "controller=dk_mpc"], "error: mc.reference: 'tfo_mpc' is not among controller.methods"),
    ("monte_carlo", [*TINY_MC, "controller.methods=[dk_mpc,tfo_mpc]", "mc.ablation.controllers=[dk_fosmc]"], "error: mc.ablation.controllers: ['dk_fosmc'] not among controller.methods"),
    ("monte_carlo", [*TINY_MC, "mc.ablation.models=[dkn_d20]"], "error: missing input {out}/models/dkn_d20/dkn.npz"),
    ("monte_carlo", [*TINY_MC, "mc.ablation.models=[den_l3]"], "error: mc.ablation.models: den_l3 is a jacobian model"),
    ("monte_carlo", [*TINY_MC, "mc.ablation.no_lifting=false"], "error: mc.ablation.no_lifting: renamed; use mc.ablation.models"),
    ("monte_carlo", [*TINY_MC, "hydra/launcher=nope"], "error: hydra.launcher: unknown option 'nope'"),
    # the robustness map and the capture scenario
    ("robustness", [*TINY_MAP, "robustness.axes.spread=[]"], "error: robustness.axes.spread: need at least one value (an empty axis has no cell)"),
    ("robustness", [*TINY_MAP, "robustness.axes.heavier=[1.0,1.0]"], "error: robustness.axes.heavier: values repeat"),
    ("robustness", [*TINY_MAP, "robustness.episodes=0"], "error: robustness.episodes: must lie in [1, inf)"),
    ("robustness", [*TINY_MAP, "robustness.heatmap.episodes=3"], "error: robustness.heatmap.episodes: must lie in [0, 2] (robustness.episodes)"),
    ("robustness", [*TINY_MAP, "robustness.heatmap.axes=[spread,spread]"], "error: robustness.heatmap.axes: need two different axes"),
    ("robustness", [*TINY_MAP, "robustness.bands.edge=[1.1,0.9]"], "error: robustness.bands.edge: expected [low, high]"),
    ("robustness", [*TINY_MAP, "robustness.axes.distance=[far]"], "error: robustness.axes.distance"),
    ("robustness", [*TINY_MAP, "robustness.shard=4", "robustness.num_shards=4"], "error: robustness.shard: must lie in [-1, 3]"),
    ("capture", [*TINY_CAPTURE, "capture.masses=[-1.0]"], "error: capture.masses: must lie in (0, inf) [kg]"),
    ("capture", [*TINY_CAPTURE, "capture.masses=[]"], "error: capture.masses: need at least one payload mass"),
    ("capture", [*TINY_CAPTURE, "capture.time=1.5"], "error: capture.time: must lie in (0, 1) [s] (capture.duration"),
    ("capture", [*TINY_CAPTURE, "capture.record_episode=2"], "error: capture.record_episode: must lie in [-1, 1] (capture.episodes)"),
    # online self-learning
    ("adaptation", [*TINY_ADAPT, "adaptation.methods=[]"], "error: adaptation.methods: need at least one controller"),
    ("adaptation", [*TINY_ADAPT, "adaptation.capture_episodes=0", "adaptation.map_episodes=0"], "error: adaptation.capture_episodes: no episodes at all"),
    ("adaptation", [*TINY_ADAPT, "adaptation.record_episode=2"], "error: adaptation.record_episode: must lie in [-1, 1]"),
    ("adaptation", [*TINY_ADAPT, "adaptation.adaptive=none"], "error: adaptation.adaptive: must be one of rls, rls_model, rls_input, rls_jacobian"),
    ("adaptation", [*TINY_ADAPT, "adaptation.methods=[tfo_mpc,nope]"], "error: adaptation.methods[1]: unknown controller 'nope'"),
    ("adaptation", [*TINY_ADAPT, "adaptation.methods=[dk_fosmc]"], "error: adaptation.methods: dk_fosmc does not learn online"),
    ("control_case1", [*TINY_CASE, "controller.adapt=magic"], "error: controller.adapt: must be one of none, rls, rls_model, rls_input, rls_jacobian"),
    ("control_case1", [*TINY_CASE, "controller.forgetting=0"], "error: controller.forgetting: must lie in (0, 1]"),
    # tables
    ("tables", ["tables.cases=[3]"], "error: tables.cases: the paper has cases 1 and 2"),
    ("tables", ["tables.den_layers=[7]", "+tables.paper_table3.7=1e-4"], "error: missing input {out}/models/den_l7/metrics.json (run the `train_den den.hidden_layers=7` stage first)"),
    ("tables", ["tables.den_layers=[5]"], "error: tables.paper_table3: no paper value for [5]"),
]
PLUGINS = ["hydra.searchpath=[file://examples/conf]", "plugins=examples"]


@pytest.fixture(scope="module")
def scratch(tmp_path_factory, data_out, den_out, dkn_out):
    tmp = tmp_path_factory.mktemp("bad")
    raw = pd.read_parquet(data_out / "sim" / "trajectories.parquet")
    raw.iloc[:0].to_parquet(tmp / "empty.parquet")
    raw.drop(columns=["u3"]).to_parquet(tmp / "schema.parquet")
    (tmp / "empty_out").mkdir()
    (tmp / "corrupt" / "sim").mkdir(parents=True)
    (tmp / "corrupt" / "sim" / "trajectories.parquet").write_text("not parquet")
    shutil.copytree(data_out / "dataset", tmp / "truncated" / "dataset")
    ckpt = tmp / "truncated" / "models" / "dkn_d16" / "model.ckpt"
    ckpt.parent.mkdir(parents=True)
    ckpt.write_bytes((dkn_out[0] / "model.ckpt").read_bytes()[:5000])
    wrong = tmp / "wrong_kind"   # a DEN export where the DKN's belongs
    shutil.copytree(data_out / "dataset", wrong / "dataset")
    shutil.copytree(den_out[0], wrong / "models" / "den_l3")
    (wrong / "models" / "dkn_d16").mkdir()
    shutil.copy(den_out[0] / "den.npz", wrong / "models" / "dkn_d16" / "dkn.npz")
    return tmp


@pytest.mark.parametrize("stage, args, start", BAD_INPUTS, ids=[f"{s}:{a[-1]}" for s, a, _ in BAD_INPUTS])
def test_bad_input_is_one_line_and_changes_nothing(mc_out, scratch, stage, args, start):
    out = mc_out[0]
    args = [b for a in args for b in (PLUGINS if a == "{plugins}" else [a.replace("{tmp}", str(scratch))])]
    start = start.replace("{tmp}", str(scratch)).replace("{out}", str(out))
    before = tree_digest(out), tree_digest(scratch)
    code, err = run_stage(f"pipelines.{stage}", f"out_dir={out}", *args)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith(start), err
    assert "Traceback" not in err
    assert (tree_digest(out), tree_digest(scratch)) == before


@pytest.mark.slow
def test_cli_config_error_is_one_line(tmp_path):
    """The same table's code path through the real command line (the other CLI cases: tests/test_stages.py,
    tests/test_control_stage.py)."""
    from tests.stage_utils import run_cli
    res = run_cli("pipelines.simulate", "seed=abc", f"out_dir={tmp_path / 'never'}")
    assert res.returncode == 2 and res.stderr.strip() == "error: seed: expected an integer in [0, inf), got 'abc'"
    assert not (tmp_path / "never").exists()


# -- physics guards over random configurations and parameter scalings (hypothesis) -----------------

scales = st.lists(st.floats(0.8, 1.2), min_size=7, max_size=7).map(np.array)
angles = st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6).map(np.array)
rates = st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6).map(np.array)
PHYSICS = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@PHYSICS
@given(ms=scales, js=scales, dtheta0=angles, rate=rates, torque=rates)
def test_momentum_stays_zero_under_any_torque(robot, plant, ms, js, dtheta0, rate, torque):
    sim = Simulator.of(robot, plant.replace(**{"disturbance.enabled": True}), RobotVariation(ms, js))
    sim.reset(plant.theta0 + dtheta0, rate)
    for k in range(20):
        sim.step(torque[None, :] * np.cos(0.3 * k))
    p = sim.momentum()[0]
    assert np.abs(p[:3]).max() < 1e-9 and np.abs(p[3:]).max() < 1e-9


@PHYSICS
@given(ms=scales, js=scales, dtheta0=angles, rate=rates)
def test_energy_is_conserved_without_torque(robot, plant, ms, js, dtheta0, rate):
    sim = Simulator.of(robot, plant, RobotVariation(ms, js))
    sim.reset(plant.theta0 + dtheta0, rate)
    e0 = sim.kinetic_energy()[0]
    for _ in range(20):
        sim.step(np.zeros((1, 6)))
    assert sim.kinetic_energy()[0] == pytest.approx(e0, rel=1e-8)


@PHYSICS
@given(ms=scales, js=scales, dtheta0=angles, rate=rates)
def test_generalized_jacobian_predicts_the_ee_velocity(robot, plant, ms, js, dtheta0, rate):
    """J_g(q) dtheta against a central finite difference of the simulated EE path (zero momentum)."""
    h = 1e-4
    fine = plant.replace(dt=h, substeps=1)
    theta = plant.theta0 + dtheta0
    fwd, back = Simulator.of(robot, fine, RobotVariation(ms, js)), Simulator.of(robot, fine, RobotVariation(ms, js))
    fwd.reset(theta, rate)
    back.reset(theta, -rate)              # time reversal: at rest torque-free, x(-h) is x(h) of -rate
    fwd.step(np.zeros((1, 6)))
    back.step(np.zeros((1, 6)))
    v_fd = (fwd.measure().ee[0] - back.measure().ee[0]) / (2 * h)
    model = build_model(plant_robot(robot, plant, (ms, js)))
    data = model.createData()
    v = generalized_jacobian(model, data, neutral(model, theta)) @ rate
    assert np.linalg.norm(v_fd - v) < 1e-6 + 1e-5 * np.linalg.norm(v)
    assert np.allclose(ee_position(model, data, neutral(model, theta)), fwd.measure().ee[0], atol=1e-3)


# -- interruption: SIGINT and SIGKILL mid-run, then the rerun equals an uninterrupted run -----------

def _kill_after_start(module, args, sig, wait_for):
    """Start `python -m module args`; send ``sig`` once ``wait_for(output lines so far)`` is true."""
    import os
    import signal
    import subprocess
    import sys
    import threading
    import time

    from tests.stage_utils import ROOT

    env = dict(os.environ, RERUN_ANALYTICS="off", HYDRA_FULL_ERROR="0")
    # SIGINT as a terminal sends it, even where the tests run in a shell's background job (which starts with SIGINT
    # ignored, inherited by every child: Python then never raises KeyboardInterrupt)
    proc = subprocess.Popen([sys.executable, "-m", module, *args], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(iter(proc.stdout.readline, "")), daemon=True)
    reader.start()
    t0 = time.monotonic()
    while proc.poll() is None and not wait_for(lines) and time.monotonic() - t0 < 120:
        time.sleep(0.01)
    proc.send_signal({"INT": signal.SIGINT, "KILL": signal.SIGKILL}[sig])
    proc.wait(timeout=60)
    reader.join(timeout=10)
    return proc.returncode, "".join(lines)




def _numbers(d):
    """The numbers-bearing files under ``d`` (logs aside): the time series loaded with their wall-clock
    columns dropped; every CSV, JSON and export as bytes (later stages read them: no clock may leak in)."""
    out = {}
    for p in sorted(d.rglob("*")):
        if not p.is_file() or "logs" in p.parts or p.name == "timing.csv":   # wall clock by design
            continue
        name = p.relative_to(d).as_posix()
        if p.suffix == ".parquet":
            t = pd.read_parquet(p)
            out[name] = t.drop(columns=[c for c in t.columns if c in CLOCK])
        elif p.suffix in (".npz", ".json", ".csv"):
            out[name] = p.read_bytes()
    return out


@pytest.mark.slow
@pytest.mark.parametrize("sig", ["INT", "KILL"])
def test_an_interrupted_monte_carlo_resumes_without_redoing_episodes(mc_out, tmp_path, sig):
    from pipelines import monte_carlo
    from tests.stage_utils import compose_stage

    out, first = mc_out
    # one episode per lockstep run: episodes finish one by one, so the signal lands with work left (in one batch of
    # all four they are stored within milliseconds of each other, and the run could end before the signal did)
    args = [*TINY_MC, "record.enabled=false", "mc.batch=1"]
    work = inputs_only(out, tmp_path / "out")
    store = lambda: list((work / ".cache" / "monte_carlo").glob("*/episode_*.parquet"))  # noqa: E731
    code, _ = _kill_after_start("pipelines.monte_carlo", [f"out_dir={work}", *args], sig, lambda _: len(store()) >= 1)
    done = len(store())
    assert code != 0 and 1 <= done < 4 and not (work / "monte_carlo").exists()   # no half-written merge
    assert sig == "KILL" or not list(work.glob(".cache/monte_carlo/*/.episode_*"))   # SIGINT cleans up
    again = monte_carlo.run(compose_stage("monte_carlo", work, args))
    assert again["computed"] == 4 - done
    drop = lambda f: f.drop(columns=[c for c in f.columns if c in CLOCK])  # noqa: E731
    pd.testing.assert_frame_equal(drop(again["frame"]), drop(first["frame"]))   # the session's uninterrupted run


@pytest.mark.slow
@pytest.mark.parametrize("stage, args, sig, target, started", [
    ("simulate", ["sim.num_trajectories=4", "sim.steps=600", "sim.excitation.workers=1", "record.enabled=false"],
     "INT", "sim", "simulating"),
    ("train_den", TINY_DEN, "KILL", "models/den_l3", "epoch 1/"),
    ("control_case1", [*TINY_CASE, "record.enabled=false"], "KILL", "control/case1", "case 1 tfo_mpc"),
], ids=["simulate-SIGINT", "train_den-SIGKILL", "control_case1-SIGKILL"])
def test_an_interrupted_stage_leaves_no_partial_output_and_reruns_to_the_same(cases_out, tmp_path, stage, args, sig,
                                                                              target, started):
    """The reference is the session's uninterrupted run with the same settings (the tiny models and case 1);
    simulate's is run here."""
    data_out = cases_out[0]
    work = inputs_only(data_out, tmp_path / "out", ("sim", "dataset", "models"))
    shutil.rmtree(work / target, ignore_errors=True)
    code, log = _kill_after_start(f"pipelines.{stage}", [f"out_dir={work}", *args], sig,
                                  lambda lines: any(started in line for line in lines))   # inside the work
    assert code != 0 and started in log and not (work / target).exists(), log[-2000:]   # nothing half-written
    ok, err = run_stage(f"pipelines.{stage}", f"out_dir={work}", *args)
    assert ok == 0, err
    ref = data_out
    if stage == "simulate":
        ref = tmp_path / "ref"
        assert run_stage(f"pipelines.{stage}", f"out_dir={ref}", *args)[0] == 0
    got, want = _numbers(work / target), _numbers(ref / target)
    assert got.keys() == want.keys() and got, target
    for name, value in got.items():
        if isinstance(value, pd.DataFrame):
            pd.testing.assert_frame_equal(value, want[name], obj=name)
        else:
            assert value == want[name], name


# -- determinism -----------------------------------------------------------------------------------

def test_same_seed_gives_identical_bytes_across_runs_and_worker_counts(data_out, dkn_out, tmp_path):
    """simulate -> dataset -> train_dkn again with 2 simulation processes (the session's run used 1): the
    trajectories, the splits, the export and the metrics are byte-identical (training is deterministic=True)."""
    from tests.conftest import TINY_DATA
    from tests.stage_utils import TINY_SIM

    files = ["sim/trajectories.parquet", "dataset/train.parquet", "dataset/test.parquet", "dataset/stats.json",
             "models/dkn_d16/dkn.npz", "models/dkn_d16/metrics.json"]
    out = tmp_path / "w2"
    for module, args in (("simulate", [*TINY_SIM, *TINY_DATA, "sim.excitation.workers=2"]), ("dataset", []),
                         ("train_dkn", TINY_DKN)):
        code, err = run_stage(f"pipelines.{module}", f"out_dir={out}", *args)
        assert code == 0, err
    assert json.loads((out / "models/dkn_d16/metrics.json").read_text())["test_rmse_multistep"] > 0
    for f in files:
        assert (out / f).read_bytes() == (data_out / f).read_bytes(), f


def test_config_interpolation_has_no_resolver_that_runs_commands():
    """What OmegaConf/Hydra may evaluate in a config: reading values and environment variables, never a shell."""
    from omegaconf.basecontainer import BaseContainer

    import pipelines.monte_carlo  # noqa: F401  (imports every registration a stage makes)
    from tests.stage_utils import compose_config

    compose_config("monte_carlo")   # Hydra registers its own (hydra, now) while composing
    allowed = {"oc.env", "oc.create", "oc.deprecated", "oc.decode", "oc.select", "oc.dict.keys", "oc.dict.values",
               "hydra", "now", "python_version"}
    resolvers = set(BaseContainer._resolvers)
    assert resolvers and resolvers <= allowed, resolvers - allowed


def test_every_recording_opens_in_a_layout(cases_out, mc_out):
    """Every .rrd the stages wrote in this session (simulate, training, both cases, the Monte Carlo study)
    carries a blueprint with views the viewer opens with."""
    from ffsr.record import blueprint_views

    files = sorted((cases_out[0] / "recordings").rglob("*.rrd"))
    assert {p.parent.name for p in files} >= {"den_l3", "dkn_d16", "case1", "monte_carlo"}
    for path in files:
        views = blueprint_views(path)
        assert views and all(name for _, name, _ in views), path
