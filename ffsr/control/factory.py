"""Controllers by name, built from the nominal robot, the learned exports and the settings."""
from __future__ import annotations

from dataclasses import dataclass

from ffsr.config import ControllerSettings, PlantSettings, RobotParams
from ffsr.control.dk_fosmc import DKFOSMC
from ffsr.control.dk_mpc import DKMPC
from ffsr.control.exp_ctfosmc import ExpCTFOSMC
from ffsr.control.joint_reference import DENReference, JacobianReference
from ffsr.control.tfo_mpc import TFOMPC

LABELS = {"tfo_mpc": "TFO-MPC (proposed)", "dk_mpc": "DK-MPC", "dk_fosmc": "DK-FOSMC", "exp_ctfosmc": "Exp-CTFOSMC"}


@dataclass(frozen=True)
class ControlModels:
    """What a controller may know: the nominal robot and the learned exports, never the plant."""

    nominal: RobotParams
    den: object   # ExportedDEN
    dkn: object   # ExportedDKN


def build_controller(name: str, models: ControlModels, s: ControllerSettings, plant: PlantSettings):
    """A fresh controller ``name`` for one robot, at the plant's control period and torque box."""
    dt, u_max = plant.dt, plant.torque_limit
    den_ref = DENReference(models.den, s.kp, dt)
    if name == "tfo_mpc":
        return TFOMPC(den_ref, models.dkn, s, dt, u_max)
    if name == "dk_mpc":
        return DKMPC(den_ref, models.dkn, s, dt, u_max)
    if name == "dk_fosmc":
        return DKFOSMC(den_ref, models.dkn, s, dt)
    if name == "exp_ctfosmc":
        ref = JacobianReference(models.nominal, s.kp, dt) if s.exp_reference == "jacobian" else den_ref
        return ExpCTFOSMC(ref, models.nominal, s, dt)
    raise ValueError(f"unknown controller {name!r}")
