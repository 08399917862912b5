"""The paper's tracking experiments: one plant, one EE reference, each controller in turn.

Every controller starts from the same state (``case.theta0`` at rest, zero momentum) on a fresh plant
and sees only the measurements, the nominal robot and the learned models. :class:`ControlSetup` is what
every closed-loop stage builds its controllers from: the registry's specs of ``controller.methods`` (with
the run's plug-ins), the Jacobian model and the lifted models, loaded once.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ffsr import artifacts
from ffsr.config import CaseSettings, ConfigError, ControllerSettings, PlantSettings, ReadingSettings, RobotParams
from ffsr.control import registry as controllers
from ffsr.control.registry import ControlContext, ControllerSpec
from ffsr.episode import EpisodeResult, run_episode
from ffsr.interfaces import Controller, JacobianModel, LiftedModel
from ffsr.io import InputDataError, require_file
from ffsr.learn import registry as models
from ffsr.learn.registry import ModelSpec
from ffsr.metrics import control_metrics
from ffsr.plugins import Plugins
from ffsr.references import EEPath
from ffsr.robot import arm_reach, build_model, shoulder_position
from ffsr.sim import RobotVariation, Simulator
from ffsr.variants import Variant, check_gain_variants, gain_variants, model_variants

log = logging.getLogger(__name__)


def check_reachable(robot: RobotParams, case: CaseSettings, steps: int = 400) -> None:
    """ConfigError (naming case.target) when the reference leaves the sphere the stretched arm spans
    around joint 1 at the start. The base drifts a few cm at most, so this is a loose necessary test."""
    path = EEPath.from_case(case).at(np.linspace(0.0, case.duration, steps))
    model = build_model(robot)
    shoulder = shoulder_position(model, model.createData(), case.theta0)
    far = float(np.max(np.linalg.norm(path - shoulder, axis=1)))
    reach = arm_reach(robot)
    if far > reach:
        raise ConfigError(f"{case.key('target')}: the reference comes {far:.2f} m from joint 1, beyond the "
                          f"arm's reach {reach:.2f} m (allowed: within {reach:.2f} m of "
                          f"{np.round(shoulder, 3).tolist()})")


@dataclass(frozen=True)
class ControlSetup:
    """The controllers of a run and everything they are built from. ``lifted`` maps a model name to the
    loaded model, ``settings.model`` first; ``model_specs`` their declarations; ``plugin_settings`` the validated
    settings of the run's plug-in controllers (a built-in's own settings are a group of ``settings``)."""

    nominal: RobotParams
    settings: ControllerSettings
    specs: dict[str, ControllerSpec]
    jacobian: JacobianModel
    lifted: dict[str, LiftedModel]
    model_specs: dict[str, ModelSpec] = field(default_factory=dict)
    plugin_settings: dict = field(default_factory=dict)
    tuned: dict = field(default_factory=dict)   # method -> its tuned gains' (key, value) pairs (controller.gains=tuned)

    def own(self, method: str, settings: ControllerSettings):
        """Controller ``method``'s own settings, or None when it has none."""
        if method in self.plugin_settings:
            return self.plugin_settings[method]
        return getattr(settings, method, None) if method in type(settings).model_fields else None

    def context(self, plant: PlantSettings, model: str | None = None, adapt: str | None = None,
                method: str | None = None, changes: tuple = ()) -> ControlContext:
        """``changes``: (key, value) pairs on top of the tuned gains (``tuned``); a key ``plugins.<name>.<field>``
        changes a plug-in's own settings, any other the controller node."""
        settings = self.settings if adapt is None else self.settings.replace(adapt=adapt)
        settings, own = self.settings_of(method, settings, (*self.tuned.get(method, ()), *changes) if method
                                         else tuple(changes))
        return ControlContext.of(self.nominal, self.jacobian, self.lifted[model or self.settings.model],
                                 settings, plant, own)

    def settings_of(self, method: str | None, settings: ControllerSettings, changes: tuple):
        """(controller node, own settings) of ``method`` with ``changes`` applied; a ConfigError or TypeError for a
        change that is not a valid setting."""
        own = self.own(method, settings) if method else None
        plugin = own is not None and method in self.plugin_settings
        if plugin:
            mine = {k[len(own.path) + 1:]: v for k, v in changes if k.startswith(f"{own.path}.")}
            changes = tuple((k, v) for k, v in changes if not k.startswith(f"{own.path}."))
            own = own.replace(**mine) if mine else own
        if changes:
            settings = settings.replace(**dict(changes))
            own = own if plugin else self.own(method, settings) if method else None
        return settings, own

    def with_settings(self, settings: ControllerSettings) -> "ControlSetup":
        """The same controllers and models under other hyperparameters (``settings.replace(...)``)."""
        return replace(self, settings=settings)

    def build(self, method: str, plant: PlantSettings, model: str | None = None, adapt: str | None = None,
              changes: tuple = ()) -> Controller:
        """A fresh controller ``method`` for one robot, on ``model`` (default ``controller.model``), with online
        adaptation ``adapt`` (default ``controller.adapt``) and the settings ``changes`` ((key, value) pairs)."""
        return self.specs[method].build(self.context(plant, model, adapt, method, changes))

    def inputs(self, out: Path) -> list[Path]:
        """The files under ``out`` that the models are made from."""
        jac = self.model_specs[self.settings.jacobian]
        return [*jac.inputs(out), *(p for name in self.lifted for p in self.model_specs[name].inputs(out))]

    def describe(self) -> dict:
        """Labels and paper columns of the controllers, kinds and labels of the models (kept with the outputs)."""
        return {"controllers": {n: s.describe() for n, s in self.specs.items()},
                "models": {n: s.describe() for n, s in self.model_specs.items()}}


def load_setup(out: Path, robot: RobotParams, ctrl: ControllerSettings, plugins: Plugins,
               methods=None, extra_models=(), methods_key: str = "controller.methods",
               models_key: str = "mc.ablation.models", train_seed: int = 0) -> ControlSetup:
    """Resolve ``methods`` (default ``controller.methods``) and load ``controller.jacobian``,
    ``controller.model`` and ``extra_models`` from ``out``; one-line errors naming the key at fault. With
    ``train_seed`` k, every trained model named without a seed is its training seed k's (``<name>_seed<k>``) under
    its own name, so a run on seed k's models names its controllers and variants as seed 0's does; a name with its
    seed (``dkn_d30_seed1``) is that seed's model (``ModelSpec.under_train_seed``)."""
    specs = controllers.resolve(ctrl.methods if methods is None else methods, plugins.controllers, methods_key)
    jac = models.resolve(ctrl.jacobian, "jacobian", plugins.models, "controller.jacobian").under_train_seed(
        train_seed, "controller.jacobian")
    wanted = {ctrl.model: models.resolve(ctrl.model, "lifted", plugins.models, "controller.model").under_train_seed(
        train_seed, "controller.model")}
    for name in extra_models:
        if name not in wanted:
            wanted[name] = models.resolve(name, "lifted", plugins.models, models_key).under_train_seed(train_seed,
                                                                                                      models_key)
    lifted = {name: spec.load_from(out, robot) for name, spec in wanted.items()}
    tuned = {m: load_tuned(out, m) for m in specs} if ctrl.gains == "tuned" else {}
    setup = ControlSetup(robot, ctrl, specs, jac.load_from(out, robot), lifted, {ctrl.jacobian: jac, **wanted},
                         plugins.settings, tuned)
    for m, changes in tuned.items():
        try:
            setup.settings_of(m, ctrl, changes)
        except (ConfigError, TypeError) as e:
            raise InputDataError(f"{artifacts.tuned_gains_path(out, m)}: not gains of {m} under this config ({e}; "
                                 f"rerun python -m pipelines.tune controller={m})") from None
    return setup


def load_tuned(out: Path, method: str) -> tuple[tuple[str, object], ...]:
    """Controller ``method``'s tuned gains (``artifacts.tuned_gains_path``) as (key, value) settings, in order."""
    import yaml

    path = require_file(artifacts.tuned_gains_path(out, method), f"tune controller={method}")
    gains = (yaml.safe_load(path.read_text()) or {}).get("gains")
    if not isinstance(gains, dict) or not gains:
        raise InputDataError(f"{path}: no 'gains' mapping (rerun python -m pipelines.tune controller={method})")
    return tuple(gains.items())


@dataclass
class CaseRun:
    """One controller on one case: the time series, the metrics (``ffsr.metrics``) and the wall time [s]."""

    result: EpisodeResult
    metrics: dict
    wall_time_s: float


def run_controller(setup: ControlSetup, plant: PlantSettings, path: EEPath, theta0: np.ndarray, duration: float,
                   method: str, model: str | None = None, variation: RobotVariation = RobotVariation(),
                   final_window: float = 1.0, changes: tuple = ()) -> CaseRun:
    """Controller ``method`` (on lifted ``model``, default ``controller.model``; its settings ``changes``) from rest at
    ``theta0`` [rad] tracking ``path`` for ``duration`` [s] on a fresh plant (``sim.*`` and the robot's
    ``variation``); metrics with their final window [s]."""
    steps = int(round(duration / plant.dt))
    sim = Simulator.of(setup.nominal, plant, variation)
    sim.reset(theta0)
    controller = setup.build(method, plant, model, changes=changes)
    t0 = time.perf_counter()
    res = run_episode(sim, controller, path, steps)
    wall = time.perf_counter() - t0
    metrics = control_metrics(res, plant.dt, final_window=final_window, torque_limit=plant.torque_limit)
    metrics["qp_failures"] = int(getattr(controller, "qp_failures", 0))
    metrics["wall_s_per_simulated_s"] = wall / duration
    return CaseRun(res, metrics, wall)


def run_case(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, method: str) -> CaseRun:
    return run_variant(setup, plant, case, Variant(method, method, setup.settings.model))


def reading_variants(setup: ControlSetup, readings: ReadingSettings, plugins: Plugins) -> list[Variant]:
    """The case variants of ``readings`` among the controllers run: every controller that uses a model on every model
    of ``readings.models`` (other than ``controller.model``), then every gain reading of a controller run (one of a
    controller not run is left out; of no controller at all, or of a setting it lacks, a ConfigError)."""
    users = [m for m, spec in setup.specs.items() if spec.uses_model]
    gains = gain_variants(readings.gains, setup.settings.model, "readings.gains")
    check_gain_variants(gains, list(setup.specs), setup.settings, "readings.gains",
                        known=controllers.available(plugins.controllers))
    return (model_variants(users, [m for m in readings.models if m != setup.settings.model])
            + [v for v in gains if v.method in setup.specs])


def run_variant(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, v: Variant) -> CaseRun:
    run = run_controller(setup, plant, EEPath.from_case(case), case.theta0, case.duration, v.method, v.model,
                         changes=v.changes)
    m = run.metrics
    log.info("case %d %s: RMSE %.4g m, ITSE %.4g, ISCI %.4g, final %.2e m, %.1f s wall", case.id, v.name,
             m["rmse"], m["itse"], m["isci"], m["final_error"], run.wall_time_s)
    return run
