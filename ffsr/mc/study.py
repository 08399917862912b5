"""The Monte Carlo study as a whole: the episodes' context and the key of their store, and what is made
of the finished episodes (dvc metrics, quantile curves, the recorded episodes)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ffsr.cases import load_setup
from ffsr.config import ConfigError, ControllerSettings, MCSettings, PlantSettings, RobotParams
from ffsr.io import config_hash
from ffsr.mc import store
from ffsr.mc.episodes import MCContext, Variant
from ffsr.mc.stats import SUMMARY_METRICS
from ffsr.plugins import Plugins

# keys that decide no episode's numbers: left out of the store's key
# (batch: a lockstep batch gives every episode the rows it gets alone, bit for bit whatever shares its batch,
# and within 1e-9 of the one-variant-at-a-time path: tests/control/test_monte_carlo.py)
NOT_HASHED = ("shard", "num_shards", "workers", "batch", "confidence", "bootstrap_resamples", "record", "reference")


def build_context(out: Path, robot: RobotParams, plant: PlantSettings, theta_range: np.ndarray,
                  ctrl: ControllerSettings, mc: MCSettings, plugins: Plugins, seed: int,
                  raw: dict) -> tuple[MCContext, dict]:
    """The episodes' context, and the inputs that decide their numbers (hashed to name the store): the
    settings (``raw``: the plain config nodes robot, sim, controller, mc), the model files and the code an
    episode runs."""
    if mc.reference not in ctrl.methods:
        raise ConfigError(f"mc.reference: {mc.reference!r} is not among controller.methods {list(ctrl.methods)} "
                          "(every variant is paired against it)")
    if mc.ablation.episodes:
        missing = [c for c in mc.ablation.controllers if c not in ctrl.methods]
        if missing:
            raise ConfigError(f"mc.ablation.controllers: {missing} not among controller.methods {list(ctrl.methods)} "
                              "(set mc.ablation.episodes=0, or run them)")
    setup = load_setup(out, robot, ctrl, plugins, extra_models=mc.ablation.models if mc.ablation.episodes else ())
    ctx = MCContext(robot, plant, mc, theta_range, seed, setup)
    inputs = {"seed": seed, **{k: raw[k] for k in ("robot", "sim", "controller")},
              "mc": {k: v for k, v in raw["mc"].items() if k not in NOT_HASHED},
              **store.made_from(setup, out, plugins.sources)}
    return ctx, inputs


def store_key(inputs: dict) -> str:
    return config_hash(inputs)


def dvc_metrics(summary: pd.DataFrame) -> dict:
    """metrics.json: per variant, over all episodes, what `dvc exp show` compares."""
    s = summary[summary.targets == "all"]
    keys = [f"{m}_mean" for m in SUMMARY_METRICS] + ["success_rate", "n_failed"]
    return {r.variant: {k: (None if pd.isna(getattr(r, k)) else float(getattr(r, k))) for k in keys}
            for r in s.itertuples()}


def quantiles(frame: pd.DataFrame, variants: list[str], metric: str = "rmse", n: int = 21) -> pd.DataFrame:
    """The per-variant quantile function of ``metric`` (failed runs left out), for `dvc plots`."""
    q = np.linspace(0.0, 1.0, n)
    cols = {"quantile": q}
    for v in variants:
        x = frame.loc[(frame.variant == v) & ~frame.failed, metric].to_numpy(float)
        cols[v] = np.quantile(x, q) if len(x) else np.full(n, np.nan)
    return pd.DataFrame(cols)


def chosen_episodes(frame: pd.DataFrame, variant: str) -> dict[str, int]:
    """``variant``'s best, median and worst episode by RMSE (failed ones are the worst)."""
    g = frame[frame.variant == variant].copy()
    if g.empty:
        return {}
    g["order"] = g.rmse.where(~g.failed, np.inf)
    g = g.sort_values(["order", "episode"], kind="stable")
    return {"best": int(g.episode.iloc[0]), "median": int(g.episode.iloc[(len(g) - 1) // 2]),
            "worst": int(g.episode.iloc[-1])}


def rerun_variant(ctx: MCContext, episode: int, method: str):
    """Episode ``episode`` of controller ``method`` on ``controller.model`` again (deterministic), for a recording."""
    return ctx.run(ctx.draw(episode), Variant(method, method, ctx.setup.settings.model))
