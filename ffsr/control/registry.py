"""Every controller, declared once: its name, label, constructor and paper column.

The case stages, the Monte Carlo study, the benchmark and the report iterate this registry (and the
plug-ins a run declares, ``ffsr.plugins``); nothing else lists controllers. A constructor receives only
what it reads: the :class:`ControlContext` (the nominal robot, the learned models, the control period and
the torque box) hands each one its sub-groups of ``ffsr.config.ControllerSettings``.

To add a controller: its module (``reset``/``step`` for one robot, ``ffsr.interfaces.Controller``, and its own
settings group if it has hyperparameters of its own), one :class:`ControllerSpec` below, and its keys in
``conf/controller/paper.yaml`` (or, from outside the package, a plug-in: docs/architecture.md). A
``conf/controller/<name>.yaml`` only if ``controller=<name>`` should select it alone.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

from pydantic import create_model

from ffsr import config
from ffsr.config import ConfigError, PlantSettings, RobotParams
from ffsr.control.dk_fosmc import DKFOSMC, DKFOSMCSettings
from ffsr.control.dk_mpc import DKMPC
from ffsr.control.exp_ctfosmc import ExpCTFOSMC, ExpCTFOSMCSettings
from ffsr.control.joint_reference import ExplicitJacobianReference, LearnedJacobianReference
from ffsr.control.tfo_mpc import TFOMPC, TFOMPCSettings
from ffsr.interfaces import Controller, JacobianModel, LiftedModel
from ffsr.schema import Settings, param


@dataclass(frozen=True)
class ControlContext:
    """What a controller may know: the nominal robot, the learned models and its settings; never the plant.

    ``model`` is the lifted model (``controller.model``, or the one an ablation variant swaps in);
    ``jacobian`` the reference layer's Jacobian model (``controller.jacobian``).
    """

    nominal: RobotParams
    jacobian: JacobianModel
    model: LiftedModel
    settings: config.ControllerSettings
    dt: float              # control period [s]
    u_max: float           # torque box per joint [N m]
    own: Any = None        # the controller's own settings (its spec's ``settings`` group), if it has any

    @classmethod
    def of(cls, nominal: RobotParams, jacobian: JacobianModel, model: LiftedModel, settings: config.ControllerSettings,
           plant: PlantSettings, own: Any = None) -> "ControlContext":
        return cls(nominal, jacobian, model, settings, plant.dt, plant.torque_limit, own)

    def learned_reference(self, adaptive: bool = False) -> LearnedJacobianReference:
        """Eqs. 22-23 on the learned Jacobian model; ``adaptive``: corrected online when controller.adapt says so."""
        return LearnedJacobianReference(self.jacobian, self.settings.reference, self.dt,
                                        self.settings.adaptation if adaptive else None)


@dataclass(frozen=True)
class ControllerSpec:
    """A controller's declaration. ``build(context) -> Controller`` makes a fresh one for one robot;
    ``paper_column`` indexes the paper's Tables 5-6 (``conf/tables``), None for a controller the paper
    does not have (its paper columns print "-" and its claims are skipped); ``uses_model`` says whether it
    runs on ``controller.model`` (the model ablation swaps that model only); ``settings`` its own settings group
    (a ``ffsr.schema.Settings`` class; a built-in's keys sit flat in ``controller``, a plug-in's in
    ``plugins.<name>``), handed to ``build`` as ``context.own``; ``tunes`` the keys of the shared groups
    (``controller.<key>``) that are its gains: the tuning stage searches them and every field of its own settings
    that declares a search range (``ffsr.tuning.space``)."""

    name: str
    label: str
    build: Callable[[ControlContext], Controller]
    paper_column: int | None = None
    uses_model: bool = True
    settings: type[Settings] | None = None
    tunes: tuple[str, ...] = ()

    def describe(self) -> dict:
        """What the outputs keep of it, so that a report needs no registry (and no plug-in) to label a row."""
        return {"label": self.label, "paper_column": self.paper_column, "uses_model": self.uses_model}


def _tfo_mpc(c: ControlContext) -> Controller:
    s = c.settings
    return TFOMPC(c.learned_reference(adaptive=True), c.model, s.mpc, s.fractional, c.own, c.dt, c.u_max, s.adaptation,
                  s.backend)


def _dk_mpc(c: ControlContext) -> Controller:
    return DKMPC(c.learned_reference(adaptive=True), c.model, c.settings.mpc, c.dt, c.u_max, c.settings.adaptation,
                 c.settings.backend)


def _dk_fosmc(c: ControlContext) -> Controller:
    s = c.settings
    return DKFOSMC(c.learned_reference(), c.model, s.fractional, s.sliding, c.own, c.dt, s.backend)


def _exp_ctfosmc(c: ControlContext) -> Controller:
    s = c.settings
    ref = (ExplicitJacobianReference(c.nominal, s.reference, c.dt) if c.own.exp_reference == "jacobian"
           else c.learned_reference())
    return ExpCTFOSMC(ref, c.nominal, s.fractional, s.sliding, c.own, c.dt, s.backend)


# the gains each reads (docs/tuning.md): the MPCs' Q_z is not searched, as only R and Q_N relative to it change a plan
MPC_GAINS = ("kp", "R", "terminal_scale")
FRACTIONAL_GAINS = ("kp", "alpha", "lam", "xi")
BUILTIN: tuple[ControllerSpec, ...] = (
    ControllerSpec("tfo_mpc", "TFO-MPC", _tfo_mpc, paper_column=0, settings=TFOMPCSettings,
                   tunes=(*MPC_GAINS, "alpha", "lam", "xi")),
    ControllerSpec("dk_mpc", "DK-MPC", _dk_mpc, paper_column=1, tunes=MPC_GAINS),
    ControllerSpec("dk_fosmc", "DK-FOSMC", _dk_fosmc, paper_column=2, settings=DKFOSMCSettings,
                   tunes=(*FRACTIONAL_GAINS, "K")),
    ControllerSpec("exp_ctfosmc", "Exp-CTFOSMC", _exp_ctfosmc, paper_column=3, uses_model=False,
                   settings=ExpCTFOSMCSettings, tunes=(*FRACTIONAL_GAINS, "K")),
)

# the controller node: the shared groups (ffsr.config) and every built-in's own group, all flat
ControllerSettings = create_model(
    "ControllerSettings", __base__=config.ControllerSettings, __doc__=config.ControllerSettings.__doc__,
    **{s.name: (s.settings, param(flat=True)) for s in BUILTIN if s.settings is not None})


def available(plugins: Mapping[str, ControllerSpec] | None = None) -> dict[str, ControllerSpec]:
    """Every controller a run can name: the built-ins, then its plug-ins (a plug-in may not shadow one)."""
    out = {s.name: s for s in BUILTIN}
    for name, spec in (plugins or {}).items():
        if name in out:
            raise ConfigError(f"plugins.{name}: a built-in controller has that name; choose another")
        out[name] = spec
    return out


def resolve(names, plugins: Mapping[str, ControllerSpec] | None = None,
            key: str = "controller.methods") -> dict[str, ControllerSpec]:
    """The specs of ``names``, in order; a ConfigError naming ``key[i]`` and the choices for an unknown one."""
    known = available(plugins)
    out = {}
    for i, name in enumerate(names):
        if name not in known:
            raise ConfigError(f"{key}[{i}]: unknown controller {name!r} (choose: {', '.join(known)})")
        out[name] = known[name]
    return out
