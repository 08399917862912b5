"""The lifted models beyond the paper's: the objectives, the state-dependent input matrix (module, export and
the MPCs that freeze it), EDMDc, the horizon metric, and the prediction stage; each against an independent
computation."""
import json

import numpy as np
import pandas as pd
import pytest
import torch

from ffsr import artifacts, data
from ffsr.config import ConfigError
from ffsr.control.qp import CondensedMPC, make_backend
from ffsr.learn.data import DKNWindows
from ffsr.learn.dkn import DKN
from ffsr.learn.edmd import EDMDc
from ffsr.learn.evaluate import dmdc_baseline
from ffsr.learn.export import ExportedDKN
from ffsr.learn.horizon import horizon_errors, rollout_errors
from ffsr.learn.linear import LinearModel

X = data.THETA + data.DTHETA


def module(**kw) -> DKN:
    torch.manual_seed(0)
    args = dict(d=20, blocks=1, width=16, horizon=4, alpha1=1.0, alpha2=1.0, lr=1e-3, x_mean=[0.3] * 12,
                x_scale=list(np.linspace(0.5, 2.0, 12)), u_scale=[0.2, 0.4, 0.3, 0.05, 0.05, 0.01], weight_decay=0.0)
    m = DKN(**(args | kw))
    with torch.no_grad():   # away from the identity start, so every term is exercised
        m.A.weight.add_(0.01 * torch.randn_like(m.A.weight))
        m.B.weight.add_(0.05 * torch.randn_like(m.B.weight))
        if m.G is not None:
            m.G.net[-1].weight.normal_(0, 0.1)
    return m.double().eval() if False else m.eval()


def batch(n=8, S=4):
    g = torch.Generator().manual_seed(1)
    return torch.randn(n, S + 1, 12, generator=g), torch.randn(n, S, 6, generator=g) * 0.3


def similar(m: DKN, c: float) -> DKN:
    """The same dynamics with Phi scaled by c: encoder output x c, A -> T A T^-1, B -> T B, T = diag(I, c I)."""
    other = module(**{k: v for k, v in m.hparams.items() if k in ("objective", "discount")})
    other.load_state_dict(m.state_dict())
    T = torch.ones(m.hparams.d)
    T[12:] = c
    with torch.no_grad():
        other.encoder.out.weight.mul_(c)
        other.A.weight.copy_(T[:, None] * m.A.weight / T[None, :])
        other.B.weight.copy_(T[:, None] * m.B.weight)
    return other


def test_the_objectives_are_eq_19_its_state_part_and_its_scale_free_form():
    x, u = batch()
    paper, state, relative = (module(objective=o) for o in ("paper", "state", "relative"))
    for m in (paper, state, relative):
        m.load_state_dict(paper.state_dict())
    with torch.no_grad():
        z = paper.lift(x)
        z_hat = paper.rollout(z[:, 0], u)
        lifted = ((z[:, 1:] - z_hat) ** 2).sum((-1, -2)).mean()
        st = ((x[:, 1:] / paper.x_scale - z_hat[..., :12]) ** 2).sum((-1, -2)).mean()
        phi_err = ((z[:, 1:, 12:] - z_hat[..., 12:]) ** 2).sum((-1, -2)).mean() / (z[:, 1:, 12:] ** 2).sum((-1, -2)).mean()
        assert float(paper._loss((x, u))["loss"]) == pytest.approx(float(lifted + st), rel=1e-6)
        assert float(state._loss((x, u))["loss"]) == pytest.approx(float(st), rel=1e-6)
        assert float(relative._loss((x, u))["loss"]) == pytest.approx(float(phi_err + st), rel=1e-6)


def test_only_the_papers_lifted_term_rewards_a_shrinking_phi():
    """The same model with Phi scaled by 1/10 predicts x identically; the Phi part of eq. 19's lifted term (the lifted
    term less its x part, which is the state term) falls 100x, the relative one does not move: the collapse the
    paper's objective allows, and the one ``relative`` removes."""
    x, u = batch()
    for objective in ("paper", "relative"):
        m = module(objective=objective)
        small = similar(m, 0.1)
        with torch.no_grad():
            a, b = m._loss((x, u)), small._loss((x, u))
        assert float(b["state"]) == pytest.approx(float(a["state"]), rel=1e-4)
        phi_part = (lambda p: p["lifted"] - p["state"]) if objective == "paper" else (lambda p: p["lifted"])
        ratio = float(phi_part(b) / phi_part(a))
        assert ratio == pytest.approx(0.01 if objective == "paper" else 1.0, rel=1e-3), objective


def test_the_state_objective_discounts_the_later_steps():
    x, u = batch()
    flat, discounted = module(objective="state"), module(objective="state", discount=0.5)
    discounted.load_state_dict(flat.state_dict() | {"discounts": discounted.discounts})
    with torch.no_grad():
        z_hat = flat.rollout(flat.lift(x[:, 0]), u)
        per_step = ((x[:, 1:] / flat.x_scale - z_hat[..., :12]) ** 2).sum(-1).mean(0)
        assert float(discounted._loss((x, u))["loss"]) == pytest.approx(float((per_step * 0.5 ** torch.arange(4)).sum()),
                                                                        rel=1e-6)


@pytest.mark.parametrize("kw", [{"input": "network", "input_width": 8}, {"d": 12, "objective": "state"},
                                {"activation": "silu"}], ids=["input-network", "no-lifting", "silu"])
def test_the_export_predicts_what_the_module_does(kw):
    """Physical-unit rollout of the numpy export (B(z) frozen per step, folded units) against the module."""
    m = module(**kw)
    e = ExportedDKN.from_module(m)
    x, u = batch(n=5, S=6)
    with torch.no_grad():
        want = m.predict_x(x[:, 0], u).double().numpy()
    xs, us = x.double().numpy(), u.double().numpy()
    for n in range(5):
        z = e.lift(xs[n, 0])
        for i in range(6):
            z = e.A @ z + e.input_matrix(z) @ us[n, i]
            assert np.allclose(z[:12], want[n, i], rtol=1e-4, atol=1e-5)
    assert e.state_dependent_input == ("input" in kw)
    batch_z = e.lift(xs[:, 0])   # the batch path equals the one-state path
    assert np.allclose(batch_z, np.stack([e.lift(v) for v in xs[:, 0]]), atol=1e-6)
    if e.state_dependent_input:
        assert np.allclose(e.input_matrix(batch_z), np.stack([e.input_matrix(z) for z in batch_z]), atol=1e-6)


def test_a_saved_export_loads_back(tmp_path):
    m = module(input="network", input_width=8)
    e = ExportedDKN.from_module(m)
    e.save(tmp_path / "dkn.npz")
    back = ExportedDKN.load(tmp_path / "dkn.npz")
    z = e.lift(np.linspace(-1, 1, 12))
    assert np.array_equal(back.lift(np.linspace(-1, 1, 12)), z) and np.array_equal(back.input_matrix(z), e.input_matrix(z))


def test_the_dmdc_start_is_the_least_squares_fit_in_physical_units():
    m = module()
    rng = np.random.default_rng(0)
    A_x, B_x = np.eye(12) + 0.01 * rng.normal(size=(12, 12)), 0.1 * rng.normal(size=(12, 6))
    m.init_from(A_x, B_x)
    A, B, _ = m.physical_matrices()
    assert np.allclose(A[:12, :12], A_x, atol=1e-6) and np.allclose(B[:12], B_x, atol=1e-6)


def test_b_in_the_fits_row_units_is_the_same_model_with_every_row_moved_alike():
    """input_rows=dmdc: B = diag(r) B~, r the RMS of the fit's rows in the scaled units. The started model is the
    fit in physical units, the export holds B itself, and one Adam step moves every x-row of B by the same share of
    its size, where in the scaled units it moves every entry by about lr (a 1e-4 position row by 10x itself)."""
    rng = np.random.default_rng(0)
    B_x = 0.1 * rng.normal(size=(12, 6))
    B_x[:6] *= 0.005                                  # position rows dT/2 of the rate rows, as on the plant
    A_x = np.eye(12) + 0.01 * rng.normal(size=(12, 12))
    steps = {}
    for rows in ("unit", "dmdc"):
        m = module()
        if rows == "dmdc":
            m.rows_from(B_x)
        m.init_from(A_x, B_x)
        A, B, _ = m.physical_matrices()
        assert np.allclose(B[:12], B_x, rtol=1e-5, atol=1e-12) and np.allclose(A[:12, :12], A_x, atol=1e-6)
        assert np.allclose(ExportedDKN.from_module(m).B, B)
        opt = torch.optim.Adam(m.parameters(), lr=1e-3)
        x, u = batch()
        m.train()
        m._loss((x, u))["loss"].backward()
        opt.step()
        B_after = m.physical_matrices()[1][:12]
        steps[rows] = np.linalg.norm(B_after - B_x, axis=1) / np.linalg.norm(B_x, axis=1)
    assert steps["unit"][:6].min() > 5 * steps["unit"][6:].max()          # position rows: noise against their size
    assert steps["dmdc"].max() < 3 * steps["dmdc"].min() and steps["dmdc"].max() < 0.02


def test_a_checkpoint_without_b_rows_loads_with_bs_scaled_units(tmp_path):
    """A module saved without the ``B_rows`` buffer (B trained in the scaled units) loads with ones there: the same
    physical model."""
    import lightning as L

    m = module()
    path = tmp_path / "model.ckpt"
    torch.save({"state_dict": {k: v for k, v in m.state_dict().items() if k != "B_rows"},
                "hyper_parameters": dict(m.hparams), "pytorch-lightning_version": L.__version__}, path)
    back = DKN.load_from_checkpoint(path, map_location="cpu", weights_only=False)   # this test's own file
    assert torch.equal(back.B_rows, torch.ones(m.hparams.d))
    assert all(np.array_equal(a, b) for a, b in zip(back.physical_matrices(), m.physical_matrices()))


def test_a_spliced_model_changes_one_block_of_cb_and_nothing_else(data_out, dkn_out):
    """``<base>+position:<donor>``: base's lift, A and rate rows, donor's position rows (the one-part experiment)."""
    from ffsr.learn import registry

    base, donor = registry.resolve("linear", "lifted").load(data_out), registry.resolve("dkn_d16", "lifted").load(data_out)
    for part, rows, other in (("position", slice(0, 6), slice(6, 12)), ("rate", slice(6, 12), slice(0, 6))):
        spliced = registry.resolve(f"linear+{part}:dkn_d16", "lifted").load(data_out)
        assert np.array_equal(spliced.B[rows], (donor.C @ donor.B)[rows])
        assert np.array_equal(spliced.B[other], base.B[other]) and np.array_equal(spliced.A, base.A)
    spec = registry.resolve("dkn_d16+rate:linear", "lifted")
    assert spec.for_seed(2).name == "dkn_d16_seed2+rate:linear"     # a training seed reaches the trained part only
    assert registry.resolve("linear+rate:dkn_d16_seed1", "lifted").for_seed(3).name == "linear+rate:dkn_d16_seed1"
    with pytest.raises(ConfigError, match="constant input matrix"):
        registry.resolve("linear+rate:nominal_input", "lifted").load(data_out)


def test_edmdc_recovers_a_system_that_is_linear_in_its_dictionary():
    """Data from x+ = A x + B u (linear): the least squares of EDMDc gives back A and B in the x-rows and no weight
    on the dictionary; the monomials are every s_i s_j, i <= j, of the standardised state."""
    rng = np.random.default_rng(3)
    A_true, B_true = 0.95 * np.eye(12) + 0.01 * rng.normal(size=(12, 12)), 0.1 * rng.normal(size=(12, 6))
    rows, x = [], rng.normal(size=12)
    for k in range(600):
        u = rng.normal(size=6)
        rows.append([0, k, *x, *u])
        x = A_true @ x + B_true @ u
    frame = pd.DataFrame(rows, columns=["traj", "step", *X, *data.TORQUE])
    m = EDMDc.fit(frame, "poly", 2)
    assert m.d == 12 + 78 + 1
    assert np.allclose(m.A[:12, :12], A_true, atol=1e-8) and np.allclose(m.B[:12], B_true, atol=1e-8)
    assert np.abs(m.A[:12, 12:]).max() < 1e-8
    s = (frame[X].to_numpy()[:2] - m.dictionary.mean) / m.dictionary.std
    iu = np.triu_indices(12)
    assert np.allclose(m.dictionary(frame[X].to_numpy()[:2])[:, :78], (s[:, :, None] * s[:, None, :])[:, iu[0], iu[1]])
    rbf = EDMDc.fit(frame, "rbf", 20)
    assert rbf.d == 12 + 20 + 1 and np.allclose(rbf.lift(frame[X].to_numpy()[0])[12:32].max(), 1.0, atol=0.5)


def test_the_horizon_metric_at_10_steps_is_table_4s(data_out):
    """rollout_errors (any lifted model, batched) against Table 4's no-lifting reference (its own loop)."""
    splits, norm = artifacts.load_dataset(data_out)
    _, x_std = norm.arrays(X)
    model = LinearModel.fit(splits["train"])
    ref = dmdc_baseline(splits["train"], DKNWindows.from_frame(splits["test"], 11), x_std)
    h = horizon_errors(model, splits["test"], (1, 10), x_std)
    # the reference reads Table 4's float32 windows, the horizon metric the float64 frame
    assert h.rmse[10] == pytest.approx(ref["test_rmse_multistep"], rel=1e-6)
    assert h.normalized[10] == pytest.approx(ref["test_rmse_multistep_normalized"], rel=1e-6)
    e1 = rollout_errors(model, splits["test"], 1)
    assert h.rmse[1] == pytest.approx(float(np.sqrt(np.mean(np.sum(e1 ** 2, -1)))), rel=1e-12)
    assert np.isclose(h.per_step[-1], np.sqrt(np.mean(np.sum(rollout_errors(model, splits["test"], 10)[:, -1] ** 2, -1))))


def test_the_condensed_maps_rebuilt_for_a_new_input_matrix_are_a_fresh_set_up(ctrl, plant):
    """set_input(B') on an MPC set up with B equals an MPC set up with B' (H, the maps into f), and the QP backends
    given the new H solve the new problem (against each other and a fresh daqp)."""
    rng = np.random.default_rng(5)
    d, s = 20, ctrl.mpc
    A = np.eye(d) + 0.01 * rng.normal(size=(d, d))
    C = np.eye(12, d)
    B, B2 = 0.01 * rng.normal(size=(d, 6)), 0.01 * rng.normal(size=(d, 6))
    args = (s.horizon, s.Qz, s.terminal_scale * s.Qz, s.R, plant.torque_limit)
    moved, fresh = CondensedMPC(A, B, C, *args), CondensedMPC(A, B2, C, *args)
    moved.set_input(B2)
    for name in ("Su", "H", "F_z", "F_r", "M"):
        assert np.allclose(getattr(moved, name), getattr(fresh, name), rtol=1e-12, atol=1e-14), name
    z0, r = rng.normal(size=d), rng.normal(size=12)
    f = fresh.linear_term(z0, r)
    exact = make_backend("daqp", fresh, s).solve(f).U
    for backend in ("daqp", "osqp"):
        qp = make_backend(backend, CondensedMPC(A, B, C, *args), s, varying_hessian=True)
        qp.update_hessian(fresh.H)
        assert np.abs(qp.solve(f).U - exact).max() < 1e-5, backend


class ConfigurationInput(LinearModel):
    """A stand-in with a state-dependent input matrix: the linear fit's B scaled by 1 + 0.5 sin(theta_2)."""

    state_dependent_input = True

    def input_matrix(self, z):
        return self.B * (1.0 + 0.5 * np.sin(np.asarray(z)[..., 1]))[..., None, None]


@pytest.mark.parametrize("name", ["tfo_mpc", "dk_mpc", "dk_fosmc"])
def test_the_learned_model_controllers_take_b_at_the_measured_state(name, setup, ctrl, plant, case1):
    """Each step the MPCs rebuild their QP from B(z(k)) and DK-FOSMC inverts C B(z(k)): the torque equals that of
    the same controller built on a constant-B model whose B is B(z(k))."""
    from dataclasses import replace

    from ffsr.sim import Simulator
    base = setup.lifted[ctrl.model]
    varying = ConfigurationInput(base.A, base.B)
    s = replace(setup, lifted={ctrl.model: varying})
    sim = Simulator.of(setup.nominal, plant)
    sim.reset(case1.theta0)
    m = sim.measure().robot(0)
    r_sample = type("R", (), {"p": case1.target, "dtheta": None})()
    u_varying = s.build(name, plant).step(m, r_sample)
    frozen = LinearModel(base.A, varying.input_matrix(m.x))
    u_frozen = replace(setup, lifted={ctrl.model: frozen}).build(name, plant).step(m, r_sample)
    assert np.allclose(u_varying, u_frozen, rtol=1e-7, atol=1e-9)
    assert not np.allclose(varying.input_matrix(m.x), base.B)   # the input matrix really moved


def test_the_prediction_stage_writes_every_model_against_the_horizon(prediction_out):
    out, table = prediction_out
    d = artifacts.prediction_dir(out)
    h = pd.read_csv(d / "horizon.csv").set_index("model")
    assert list(h.index) == ["linear", "edmdc_poly2", "dkn_d16", "dkn_d16_multistep"]
    assert h.loc["edmdc_poly2", "d"] == 91 and h.loc["dkn_d16", "d"] == 16
    for k in (1, 10, 30):
        assert np.all(h[f"rmse_{k}"] > 0)
    assert np.all(h.rmse_1 < h.rmse_10) and np.all(h.rmse_10 < h.rmse_30)   # errors grow with the horizon
    saved = json.loads((artifacts.model_dir(out, "dkn_d16") / "metrics.json").read_text())
    assert h.loc["dkn_d16", "rmse_10"] == pytest.approx(saved["test_rmse_multistep"], rel=1e-4)   # export vs module
    assert h.loc["dkn_d16", "phi_rms"] == pytest.approx(saved["phi_rms"])
    curve = pd.read_csv(d / "curve.csv")
    assert list(curve.step) == list(range(1, 31)) and set(curve.columns) == {"step", *h.index}
    assert (d / "horizon.png").stat().st_size > 1000


def test_the_study_collector_reads_each_study_model_beside_the_baselines(data_out, dkn_multistep_out, tmp_path,
                                                                       monkeypatch, capsys):
    from pipelines import dkn_study
    study = tmp_path / "study"
    study.mkdir()
    (study / "j_long.yaml").write_text("# @package dkn\n# twenty steps\nobjective: state\ntag: multistep\n")
    monkeypatch.setattr(dkn_study, "STUDY", study)
    csv = tmp_path / "study.csv"
    assert dkn_study.main([f"out={data_out}", f"csv={csv}"]) == 0
    t = pd.read_csv(csv).set_index("model")
    saved = json.loads((dkn_multistep_out[0] / "metrics.json").read_text())
    row = t.loc["dkn_d16_multistep"]
    assert row.study == "j_long" and row.change == "twenty steps"
    assert row.test_rmse == pytest.approx(saved["test_rmse_multistep"], rel=1e-5)
    assert row.val_rmse == pytest.approx(saved["val_rmse_multistep"], rel=1e-5)
    assert set(t.index) == {"dkn_d16_multistep", "linear", "edmdc_poly2", "edmdc_rbf100"}
    assert dkn_study.main([f"out={tmp_path / 'nothing'}", f"csv={tmp_path / 'x.csv'}"]) == 2
    assert dkn_study.main(["outt=x"]) == 2 and not (tmp_path / "x.csv").exists()
    assert [l for l in capsys.readouterr().err.splitlines()][-1].startswith("error: unknown argument 'outt=x'")
