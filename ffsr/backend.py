"""Which controller step a closed-loop stage runs (``controller.backend``), decided once, before any output is written.

- ``numpy``: the reference step.
- ``numba``: the compiled step (``ffsr.control.compiled``). Where numba or numpy's OpenBLAS functions are missing, a
  one-line ConfigError (exit 2): the user asked for it by name.
- ``auto`` (the study stages' default): the compiled step where it runs here and passes its self-check, else the
  numpy step, with one line on stderr saying why. A numpy whose BLAS is not the OpenBLAS of PyPI's wheel (conda-forge,
  Debian, Accelerate), a missing numba or a daqp release other than the one the kernel's QP calls
  (``compiled_qp.ABI``) so never stop a study.

The self-check: every controller of the run on every loaded lifted model (a controller that runs on none, on
``controller.model`` alone), both steps from the same start for a few
periods of the nominal plant; every torque must be equal bit for bit. The compiled step is numpy's to the bit by
construction (tests/control/test_compiled.py); the check is what holds that promise on a machine or a library
release the tests never saw. A store key leaves the backend out only when the check passed in the same process
(:attr:`BackendChoice.key`), so units of an unchecked compiled step never mix with numpy's.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from importlib import metadata

import numpy as np

from ffsr.config import ConfigError, PlantSettings

CHECK_STEPS = 5                                  # control periods of each controller's check episode
CHECK_OFFSET = np.array([0.03, -0.02, 0.02])     # the check's fixed target from the start's EE position [m]


@dataclass(frozen=True)
class BackendChoice:
    """``asked``: controller.backend as given; ``runs``: the step that runs (numpy or numba); ``check``: the self-check's
    result (``passed``, ``failed: <why>``, or ``not run``); ``note``: the line a stage prints on stderr ('' for none)."""

    asked: str
    runs: str
    check: str
    note: str = ""

    @property
    def key(self) -> str | None:
        """What a store key must hold of the backend: None where the numpy step runs or the compiled step passed its
        self-check in this process (their units are the same bits), else the unchecked backend."""
        return None if self.runs == "numpy" or self.check == "passed" else f"{self.runs} ({self.check})"

    def describe(self) -> dict:
        return {"asked": self.asked, "runs": self.runs, "self_check": self.check}


def compiled_missing(qp_solver: str) -> tuple[str | None, str | None]:
    """(why the compiled step cannot run here, why its QP cannot be solved in the kernel): None each where it can."""
    from ffsr.control.backends import compiled

    try:
        compiled()
    except ConfigError as e:
        return str(e), None
    from ffsr.control import compiled_qp

    if qp_solver == "daqp" and not compiled_qp.available():
        try:
            installed = metadata.version("daqp")
        except metadata.PackageNotFoundError:
            installed = "not installed"
        return None, (f"controller.backend: daqp {installed} is not the release the compiled step's QP calls "
                      f"({compiled_qp.ABI})")
    return None, None


def self_check(setup, plant: PlantSettings, steps: int = CHECK_STEPS) -> str | None:
    """None when every controller of ``setup`` (a ``ffsr.cases.ControlSetup``) on every lifted model it runs on
    (``ControllerSpec.uses_model``; one run for a controller that runs on none) gives the numpy step's torques bit for
    bit on the compiled step, over ``steps`` periods from ``plant.theta0`` toward a fixed
    target; else which one differed first, and where."""
    from ffsr.episode import FAULTS, run_episode
    from ffsr.references import EEPath
    from ffsr.sim import Simulator

    steppers = {b: setup.with_settings(setup.settings.replace(backend=b)) for b in ("numpy", "numba")}
    start = Simulator.of(setup.nominal, plant)
    start.reset(plant.theta0)
    path = EEPath(np.ravel(start.measure().robot(0).ee) + CHECK_OFFSET, np.zeros(3), np.zeros(3), 0.0)
    for method, spec in setup.specs.items():
        for model in setup.lifted if spec.uses_model else [setup.settings.model]:
            torques = {}
            for backend, s in steppers.items():
                sim = Simulator.of(s.nominal, plant)
                sim.reset(plant.theta0)
                try:
                    torques[backend] = run_episode(sim, s.build(method, plant, model), path, steps).u_cmd
                except FAULTS as e:          # a fault must be the same fault on both steps
                    torques[backend] = f"{type(e).__name__}: {e}"
            a, b = torques["numpy"], torques["numba"]
            if isinstance(a, str) or isinstance(b, str):
                if a != b:
                    return f"{method} on {model}: numpy step {a if isinstance(a, str) else 'ran'}, numba step " \
                           f"{b if isinstance(b, str) else 'ran'}"
                continue
            if not np.array_equal(a, b):
                k = int(np.argwhere(np.any(a != b, axis=-1))[0, 0])
                return (f"{method} on {model}: the torques differ at step {k} (numpy {a[k].ravel().tolist()}, "
                        f"numba {b[k].ravel().tolist()})")
    return None


def choose(setup, plant: PlantSettings):
    """The setup with ``controller.backend`` resolved to the step that runs, and the :class:`BackendChoice`. A
    ConfigError for ``numba`` asked by name where it cannot run here."""
    asked = setup.settings.backend
    if asked == "numpy":
        return setup, BackendChoice(asked, "numpy", "not run")
    missing, qp_outside = compiled_missing(setup.settings.mpc.qp_solver)
    if missing is not None:
        if asked == "numba":
            raise ConfigError(missing)
        return _numpy(setup, asked, "not run", f"{missing}: the numpy step runs")
    if qp_outside is not None and asked == "auto":
        return _numpy(setup, asked, "not run", f"{qp_outside}: the numpy step runs")
    numba = setup.with_settings(setup.settings.replace(backend="numba"))
    failed = self_check(numba, plant)
    if failed is None:
        note = f"{qp_outside}: the compiled step hands the QP to daqp's Python interface" if qp_outside else ""
        return numba, BackendChoice(asked, "numba", "passed", note)
    if asked == "auto":
        return _numpy(setup, asked, f"failed: {failed}", f"controller.backend: the compiled step's self-check failed "
                                                         f"({failed}): the numpy step runs")
    return numba, BackendChoice(asked, "numba", f"failed: {failed}",
                                f"controller.backend: numba asked by name, its self-check failed ({failed}); its units "
                                "are stored apart from the numpy step's")


def resolve(setup, plant: PlantSettings):
    """:func:`choose`, its note printed on stderr as one line (what a stage does before it writes anything)."""
    setup, choice = choose(setup, plant)
    if choice.note:
        print(f"note: {choice.note}", file=sys.stderr)
    return setup, choice


def _numpy(setup, asked: str, check: str, note: str):
    return setup.with_settings(setup.settings.replace(backend="numpy")), BackendChoice(asked, "numpy", check, note)
