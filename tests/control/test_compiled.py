"""The compiled step (``controller.backend=numba``) against the numpy step it mirrors: whole case-1 episodes on
trained models, every torque and every state bitwise equal."""
import ctypes
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from ffsr.cases import load_setup
from ffsr.config import CaseSettings, ConfigError, PlantSettings
from ffsr.episode import SERIES, run_episode
from ffsr.kernels import PINNED
from ffsr.plugins import Plugins
from ffsr.references import EEPath
from ffsr.sim import Simulator
from tests.conftest import TINY_DKN
from tests.stage_utils import compose_stage, group, run_cli

pytest.importorskip("numba")


@pytest.fixture(scope="module")
def trained(tiny_setup):
    return tiny_setup


@pytest.fixture(scope="module")
def trained_bz(data_out, trained):
    """A tiny state-dependent input matrix B(z) = B + G(theta) (dkn=input_network, d = 16)."""
    from pipelines import train_dkn

    train_dkn.run(compose_stage("train_dkn", data_out, ["dkn=input_network", *TINY_DKN, "dkn.input_width=32",
                                                        "dkn.horizon=5"]))
    return load_setup(data_out, trained.nominal, trained.settings, Plugins(), extra_models=("dkn_d16_bz",))


def case1_run(setup, method, backend, model, seconds=3.0, **changes):
    plant, case = group(PlantSettings, "control_case1"), group(CaseSettings, "control_case1")
    s = setup.with_settings(setup.settings.replace(backend=backend, **changes))
    sim = Simulator.of(s.nominal, plant)
    sim.reset(case.theta0)
    c = s.build(method, plant, model)
    return run_episode(sim, c, EEPath.from_case(case), int(round(seconds / plant.dt))), c


@pytest.mark.parametrize("model", ["dkn_d16", "linear"])
@pytest.mark.parametrize("method", ["tfo_mpc", "dk_mpc", "dk_fosmc"])
def test_compiled_step_is_the_numpy_step_bit_for_bit(trained, method, model):
    ref, _ = case1_run(trained, method, "numpy", model)
    got, c = case1_run(trained, method, "numba", model)
    assert c.compiled is not None                       # the compiled kernel ran, not the numpy fallback
    moved = np.abs(np.diff(got.ee[:, 0], axis=0)).sum()
    assert moved > 0.05, "the episode must go somewhere for the comparison to mean anything"
    for name in SERIES:
        if name != "controller_time":
            a, b = getattr(ref, name), getattr(got, name)
            assert np.array_equal(a, b, equal_nan=True), (name, np.nanmax(np.abs(a - b)))


@pytest.mark.parametrize("changes", [{}, {"exp_reference": "den"}, {"exp_form": "literal"}, {"lam": 0.75}])
def test_compiled_exp_ctfosmc_is_the_numpy_step_bit_for_bit(trained, changes):
    """The explicit baseline: pinocchio's calls from Python, the rest (J_g's and the computed torque's solves by numpy's
    own dgesv, the products by its BLAS) in the kernel; on the explicit J_g (default) or the DEN's Psi, both forms of
    eq. 32 (the literal one diverges: every series until and after it must still agree, NaN where numpy's is)."""
    seconds = 0.3 if changes.get("exp_form") == "literal" else 3.0
    ref, _ = case1_run(trained, "exp_ctfosmc", "numpy", None, seconds, **changes)
    got, c = case1_run(trained, "exp_ctfosmc", "numba", None, seconds, **changes)
    assert c.compiled is not None
    assert np.abs(np.diff(got.ee[:, 0], axis=0)).sum() > 0.01
    for name in SERIES:
        if name != "controller_time":
            a, b = getattr(ref, name), getattr(got, name)
            assert np.array_equal(a, b, equal_nan=True), (name, np.nanmax(np.abs(a - b)))


def test_a_singular_base_inertia_is_numpys_linalg_error(trained):
    """A singular mass matrix in the compiled law raises what np.linalg.solve raises (the loop's fault for that
    robot)."""
    plant, case = group(PlantSettings, "control_case1"), group(CaseSettings, "control_case1")
    for backend in ("numpy", "numba"):
        c = trained.with_settings(trained.settings.replace(backend=backend)).build("exp_ctfosmc", plant)
        sim = Simulator.of(trained.nominal, plant)
        sim.reset(case.theta0)
        m, path = sim.measure().robot(0), EEPath.from_case(case)
        c.reset(m, path.sample(m))
        model = c.reference.nominal_model
        for i in range(model.njoints):                        # massless bodies: M = 0
            model.inertias[i] = pin.Inertia.Zero()
        with pytest.raises(np.linalg.LinAlgError, match="Singular matrix"):
            c.step(m, path.sample(m))


@pytest.mark.parametrize("qp", ["daqp", "osqp"])
@pytest.mark.parametrize("method", ["tfo_mpc", "dk_mpc"])
def test_compiled_step_on_a_state_dependent_input_matrix(trained_bz, method, qp):
    """B(z): the condensed maps and H rebuilt each step by the kernel (B(z)'s own network stays numpy's)."""
    ref, _ = case1_run(trained_bz, method, "numpy", "dkn_d16_bz", 1.0, qp_solver=qp)
    got, c = case1_run(trained_bz, method, "numba", "dkn_d16_bz", 1.0, qp_solver=qp)
    assert c.compiled is not None and c.varying_input
    assert c.solves_in_kernel == (qp == "daqp")          # daqp: the whole step one kernel call
    model = trained_bz.lifted["dkn_d16_bz"]
    z = model.lift(np.concatenate([got.theta[50, 0], got.dtheta[50, 0]]))
    assert np.abs(model.input_matrix(z) - model.B).max() > 1e-6 * np.abs(model.B).max()   # B(z) is not B
    assert np.array_equal(ref.u_cmd, got.u_cmd) and np.array_equal(ref.theta, got.theta)


def test_compiled_step_with_daqp_and_another_fractional_order(trained):
    """daqp solving inside the kernel, and lambda = 0.75 (numpy's general power, not a fast path)."""
    ref, _ = case1_run(trained, "tfo_mpc", "numpy", "dkn_d16", 1.0, qp_solver="daqp", lam=0.75)
    got, c = case1_run(trained, "tfo_mpc", "numba", "dkn_d16", 1.0, qp_solver="daqp", lam=0.75)
    assert c.solves_in_kernel
    assert np.array_equal(ref.u_cmd, got.u_cmd) and np.array_equal(ref.theta, got.theta)


@pytest.mark.parametrize("method", ["tfo_mpc", "dk_mpc"])
def test_a_failing_qp_in_the_kernel_falls_back_as_the_numpy_step_does(trained, method):
    """daqp at an iteration limit of 2 fails on many steps: the kernel shifts the plan and the step counts the
    failure exactly where the numpy step does."""
    ref, a = case1_run(trained, method, "numpy", "dkn_d16", 1.0, qp_solver="daqp", qp_max_iter=2)
    got, b = case1_run(trained, method, "numba", "dkn_d16", 1.0, qp_solver="daqp", qp_max_iter=2)
    assert b.solves_in_kernel and 0 < a.qp_failures < len(ref.t)
    assert b.qp_failures == a.qp_failures
    assert np.array_equal(ref.u_cmd, got.u_cmd) and np.array_equal(ref.theta, got.theta)


def test_another_daqp_release_solves_outside_the_kernel(trained, monkeypatch):
    """A daqp whose structs are not the known layout (``compiled_qp.ABI``): the kernel makes f, daqp's Python
    model solves, the torques are the same."""
    from ffsr.control import compiled_qp

    monkeypatch.setattr(compiled_qp, "available", lambda: False)
    ref, _ = case1_run(trained, "tfo_mpc", "numpy", "dkn_d16", 0.5, qp_solver="daqp")
    got, c = case1_run(trained, "tfo_mpc", "numba", "dkn_d16", 0.5, qp_solver="daqp")
    assert c.compiled is not None and not c.solves_in_kernel
    assert np.array_equal(ref.u_cmd, got.u_cmd)


@pytest.mark.parametrize("method, adapt, qp", [("tfo_mpc", "rls", "daqp"), ("dk_mpc", "rls", "osqp"),
                                               ("tfo_mpc", "rls_input", "daqp"), ("dk_mpc", "rls_jacobian", "daqp")])
def test_an_adapting_mpc_is_the_numpy_step_bit_for_bit(trained, method, adapt, qp):
    """Online adaptation: the learners (numpy's) between the kernels, the published models and the corrected Psi in
    the kernel's QP and reference layer; the same torques, learned models and counts as the numpy step's (candidates
    checked and published often, so that the QP runs on many learned models)."""
    often = {"adapt": adapt, "adapt_every": 4, "spectral_margin": 10.0}     # the tiny model's candidates published
    ref, a = case1_run(trained, method, "numpy", "dkn_d16", 3.0, qp_solver=qp, **often)
    got, b = case1_run(trained, method, "numba", "dkn_d16", 3.0, qp_solver=qp, **often)
    assert b.compiled is not None and b.solves_in_kernel == (qp == "daqp")
    for name in SERIES:
        if name != "controller_time":
            assert np.array_equal(getattr(ref, name), getattr(got, name), equal_nan=True), name
    learners = [(a.learner, b.learner)] if a.adapt is not None else []
    if a.reference.correction is not None:
        learners.append((a.reference.correction, b.reference.correction))
        assert np.abs(b.reference.correction.delta).max() > 0                 # the kernel's J is Psi + a Delta
    assert learners
    for x, y in learners:
        assert x.counts.as_dict() == y.counts.as_dict() and x.counts.updates > 0
        assert x.counts.errors == y.counts.errors and x.counts.changes == y.counts.changes
        assert np.array_equal(x.rls.theta, y.rls.theta) and np.array_equal(x.rls.R, y.rls.R)
    if a.adapt is not None:
        assert a.learner.counts.published > 0 and np.array_equal(a.mpc.H, b.mpc.H)
        assert not np.array_equal(b.mpc.B, trained.lifted["dkn_d16"].B)      # the QP runs on a learned model


def test_configurations_without_a_kernel_run_the_numpy_step(trained, trained_bz):
    """The fixed-point horizon and online adaptation of a B(z) model have no compiled step: the same controller,
    numpy inside."""
    for setup, method, model, changes in ((trained, "tfo_mpc", "dkn_d16", {"fractional_horizon": "fixed_point"}),
                                          (trained_bz, "dk_mpc", "dkn_d16_bz", {"adapt": "rls"})):
        ref, _ = case1_run(setup, method, "numpy", model, 0.5, **changes)
        got, c = case1_run(setup, method, "numba", model, 0.5, **changes)
        assert c.compiled is None and np.array_equal(ref.u_cmd, got.u_cmd)


def test_a_reused_controller_is_the_numpy_one_too(trained):
    """Two episodes of one controller (reset between them; the QP's warm start carries over in both backends): the
    compiled memory ring is refreshed at each reset as the numpy one is."""
    plant, case = group(PlantSettings, "control_case1"), group(CaseSettings, "control_case1")
    second = {}
    for backend in ("numpy", "numba"):
        c = trained.with_settings(trained.settings.replace(backend=backend)).build("tfo_mpc", plant, "dkn_d16")
        for _ in range(2):
            sim = Simulator.of(trained.nominal, plant)
            sim.reset(case.theta0)
            second[backend] = run_episode(sim, c, EEPath.from_case(case), 100).u_cmd
    assert np.array_equal(second["numpy"], second["numba"])


def test_the_kernels_run_numpys_own_loops_of_expm1_and_power():
    """``ufunc_loop`` is the loop numpy runs (its values to the bit, on this CPU's dispatch), and a ufunc with no loop
    of one type throughout is a one-line configuration error."""
    from ffsr.control import compiled

    loop = ctypes.CFUNCTYPE(None, *[ctypes.c_void_p] * 4)
    rng = np.random.default_rng(0)
    for ufunc, dtype, x, c in ((np.expm1, np.float32, -np.abs(rng.standard_normal(100_000) * 3), None),
                               (np.power, np.float64, np.abs(rng.standard_normal(100_000)) * 1e-2, 0.6)):
        x = x.astype(dtype)
        y = np.empty_like(x)
        ops = [x] + ([np.array([c])] if c is not None else []) + [y]
        args = (ctypes.c_void_p * len(ops))(*[a.ctypes.data for a in ops])
        steps = (ctypes.c_ssize_t * len(ops))(*[0 if a.size == 1 else a.itemsize for a in ops])
        loop(compiled.ufunc_loop(ufunc, dtype))(args, ctypes.addressof(ctypes.c_ssize_t(x.size)), steps, None)
        assert np.array_equal(y, ufunc(x) if c is None else x ** c)
    with pytest.raises(ConfigError, match="isnan"):
        compiled.ufunc_loop(np.isnan, np.float32)


@pytest.mark.slow
def test_the_compiled_step_is_numpys_on_numpys_native_simd_too():
    """FFSR_KERNELS=native: on an AVX-512 CPU numpy takes SVML's expm1 and pow, whose last bit differs from libm's for
    5-25 % of the inputs, and its AVX-512 tanh; the kernels call numpy's own loops, so the episodes stay bitwise equal,
    B(z)'s too. (Where numpy has no such variant, its loops are libm's and this passes either way.)"""
    env = {k: v for k, v in os.environ.items() if k not in PINNED} | {"FFSR_KERNELS": "native"}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-p", "no:cacheprovider", __file__, "-k",
                        "(numpy_step_bit_for_bit and (dkn_d16 or changes0 or changes1)) or state_dependent"], env=env, capture_output=True, text=True,
                       cwd=Path(__file__).resolve().parents[2])
    assert r.returncode == 0, r.stdout[-3000:]
    assert r.stdout.splitlines()[-1].startswith("9 passed"), r.stdout[-500:]


def test_unknown_backend_is_one_line(tmp_path):
    r = run_cli("pipelines.control_case1", f"out_dir={tmp_path}", "controller.backend=fortran")
    assert r.returncode == 2 and "controller.backend" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_missing_library_is_a_config_error(trained, monkeypatch):
    """numpy's OpenBLAS not found (another numpy build): a ConfigError naming the key, which a stage prints as one
    line and exits 2 with (pipelines/_app.py)."""
    from ffsr.control import compiled

    monkeypatch.setattr(compiled, "blas", lambda: (_ for _ in ()).throw(
        compiled.CompiledBackendError("controller.backend: numba needs numpy's OpenBLAS, which this numpy does not load")))
    plant = group(PlantSettings, "control_case1")
    with pytest.raises(ConfigError, match="controller.backend"):
        trained.with_settings(trained.settings.replace(backend="numba")).build("tfo_mpc", plant, "dkn_d16")


def test_warm_covers_the_argument_types_of_a_step(trained):
    """``compiled.warm()`` and ``sim_compiled.warm()`` (what the loop benchmark times) compile what a step then calls:
    no further specialisation appears in an episode, the plant's integrator's included."""
    from ffsr import sim_compiled
    from ffsr.control import compiled

    compiled.warm()
    sim_compiled.warm()
    kernels = (compiled.mpc_linear_term, compiled.fosmc_torque, compiled.lift, compiled.input_maps, compiled.mpc_step, compiled.exp_torque, sim_compiled.rates, sim_compiled.rotation,
               sim_compiled.combine, sim_compiled.stage)
    before = [len(k.signatures) for k in kernels]
    for method in ("tfo_mpc", "dk_fosmc", "exp_ctfosmc"):
        case1_run(trained, method, "numba", "dkn_d16", 0.2)
    case1_run(trained, "dk_mpc", "numba", "dkn_d16", 0.2, qp_solver="daqp")
    assert [len(k.signatures) for k in kernels] == before
