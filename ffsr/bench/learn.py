"""Batch-1 latency of Psi (DEN) and z = lift(x) (DKN) from the plain-numpy exports the controllers use,
beside the LightningModule's own forward (torch eager, no_grad) and TorchScript. Freshly initialised
networks of the configured sizes: latency does not depend on the weights."""
from __future__ import annotations

import numpy as np

from ffsr.bench.result import BenchResult, per_call_us
from ffsr.config import DENSettings, DKNSettings


def bench_learn(den_s: DENSettings, dkn_s: DKNSettings, theta0: np.ndarray) -> BenchResult:
    import torch

    from ffsr.learn.den import DEN
    from ffsr.learn.dkn import DKN
    from ffsr.learn.export import ExportedDEN, ExportedDKN

    torch.set_num_threads(1)
    den = DEN(hidden_layers=den_s.hidden_layers, width=den_s.width, lr=den_s.lr, dt=0.01, in_mean=[0.0] * 10,
              in_std=[1.0] * 10, weight_decay=den_s.weight_decay).eval()
    dkn = DKN(d=dkn_s.d, blocks=dkn_s.blocks, width=dkn_s.width, horizon=dkn_s.horizon, alpha1=dkn_s.alpha1,
              alpha2=dkn_s.alpha2, lr=dkn_s.lr, x_mean=[0.0] * 12, x_scale=[1.0] * 12, u_scale=[1.0] * 6,
              weight_decay=dkn_s.weight_decay).eval()
    e_den, e_dkn = ExportedDEN.from_module(den), ExportedDKN.from_module(dkn)
    quat, theta = np.array([0.0, 0.0, 0.0, 1.0]), np.array(theta0)
    x = np.concatenate([theta, np.full(6, 0.1)])
    inp_t = torch.as_tensor(np.concatenate([quat, theta]), dtype=torch.float32)[None]
    x_t = torch.as_tensor(x, dtype=torch.float32)[None]
    if not (np.allclose(e_den.psi(quat, theta), den(inp_t)[0].detach().numpy(), atol=1e-5)
            and np.allclose(e_dkn.lift(x)[12:], dkn.lift(x_t)[0, 12:].detach().numpy(), atol=1e-5)):
        raise AssertionError("an export does not compute what its module does")
    ts_den, ts_enc = torch.jit.script(den.net), torch.jit.script(dkn.encoder)
    rows = []
    with torch.no_grad():
        for name, ours, eager, script in (
                (f"DEN Psi (l={den_s.hidden_layers}, width {den_s.width})", lambda: e_den.psi(quat, theta),
                 lambda: den(inp_t), lambda: ts_den(inp_t)),
                (f"DKN lift (d={dkn_s.d}, {dkn_s.blocks} blocks of {dkn_s.width})", lambda: e_dkn.lift(x),
                 lambda: dkn.lift(x_t), lambda: ts_enc(x_t))):
            t_ours, t_eager, t_script = per_call_us(ours), per_call_us(eager), per_call_us(script)
            rows.append({"what": name, "export_us": t_ours, "lightning_forward_us": t_eager,
                         "torchscript_us": t_script, "speedup": t_eager / t_ours})
    return BenchResult("batch-1 inference, one thread [us per call]", rows, "what")


def bench_models(out, names: tuple[str, ...], theta0: np.ndarray, plugins=None) -> BenchResult:
    """Batch-1 latency of what a controller asks of each lifted model every step, on the models the pipeline
    made under ``out`` (loaded through the registry, as the controllers get them): z = lift(x), then B(z)
    (the constant B, or the state-dependent input matrix). A model not yet made gets a row naming its stage."""
    from ffsr.io import MissingInputError
    from ffsr.learn import registry

    x = np.concatenate([np.asarray(theta0, float), np.full(6, 0.1)])
    rows = []
    for name in names:
        spec = registry.resolve(name, "lifted", plugins, "benchmark.models")
        try:
            model = spec.load_from(out)
        except MissingInputError as e:
            rows.append({"model": name, "missing": str(e).split("(", 1)[-1].rstrip(")")})
            continue
        z = model.lift(x)
        t_lift = per_call_us(lambda: model.lift(x))
        t_input = per_call_us(lambda: model.input_matrix(z))
        rows.append({"model": name, "d": int(model.d), "state_dependent_B": bool(model.state_dependent_input),
                     "lift_us": t_lift, "input_matrix_us": t_input, "per_step_us": t_lift + t_input})
    return BenchResult("every lifted model's per-step inference, batch 1, one thread [us per call]", rows, "model")
