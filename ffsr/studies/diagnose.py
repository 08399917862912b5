"""Why a Monte Carlo episode went bad: the episode rerun with what happened along it, and the same draw rerun on the
physics' models in place of the learned ones.

An episode is bad when its outcome (``ffsr.metrics.outcome``) is ``lost``, ``saturated``, ``far`` or ``faulted``;
each main controller's worst episode by RMSE is diagnosed too, bad or not. Along the rerun, sampled every
``EVERY`` steps where the measure is costly:

- ``onset_time`` [s]: when it went bad: for ``lost`` the first time after reaching the settle band that the error
  exceeds the lost line (``LOST_FACTOR`` tolerances), for ``saturated`` the first torque at the limit after the reach
  (or at all, if it never reached), for ``far`` and ``faulted`` NaN (it never was good);
- the share of torques at the limit over the run and in the final window, and the QP failures;
- ``box_excursion`` [-]: how far the joints are from the data the models learned, as the largest
  |theta_j - theta0_j| / theta_range_j (1 = the edge of the data's box), at the onset and at most, beside the
  configuration the target was placed from (``target_box_excursion``: inside ``mc.targets.box_fraction``);
- ``den_error`` [-]: ||Psi - J_g|| / ||J_g|| (Frobenius) of the DEN against the plant's own generalized Jacobian,
  at the onset and at most;
- ``lifted_error`` [rad, rad/s]: the lifted model's one-step prediction error ||C (A z + B u) - x+|| over the second
  before the onset, and at most;
- ``rate_max`` [rad/s] and the joint that reached it;
- the same draw rerun with the nominal robot's generalized Jacobian as the DEN (``nominal_jacobian``) and with the
  nominal robot's input matrix as the lifted model (``nominal_input``): their outcomes, and ``cause``, the model the
  failure follows (``the DEN`` where only the first rerun is good, ``the lifted model`` where only the second is,
  ``either model`` where both are, ``the method`` where neither is or the controller runs on no learned model).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ffsr.episode import FAULTS
from ffsr.learn import registry as models
from ffsr.learn.nominal import NominalJacobian
from ffsr.metrics import (
    BAD_OUTCOMES,
    GOOD_OUTCOMES,
    LOST_FACTOR,
    SETTLE_BAND,
    box_excursion,
    ee_error,
    outcome_of,
    saturated,
)
from ffsr.robot import build_model, generalized_jacobian
from ffsr.sim import plant_robot
from ffsr.variants import Variant

EVERY = 10                 # steps between the samples of the DEN's error
NOMINAL_INPUT = models.NOMINAL_INPUT.name          # the counterfactuals' names: the registry's models
NOMINAL_JACOBIAN = models.NOMINAL_JACOBIAN.name


def chosen(frame, variants: list[str], limit: int) -> list[tuple[str, int, bool]]:
    """(variant, episode, is it the variant's worst by RMSE) of every bad episode of ``variants`` (up to ``limit``
    per variant, worst RMSE first) and of each variant's worst episode."""
    out = []
    for v in variants:
        g = frame[frame.variant == v].assign(order=lambda x: x.rmse.where(~x.failed, np.inf))
        g = g.sort_values(["order", "episode"], ascending=[False, True], kind="stable")
        if g.empty:
            continue
        worst = int(g.episode.iloc[0])
        bad = [int(e) for e in g[g.outcome.isin(BAD_OUTCOMES)].episode][:limit]
        out += [(v, e, e == worst) for e in ([worst] + [e for e in bad if e != worst] if limit else [worst])]
    return out


def _with(study, **setup_changes):
    """``study`` on its setup with ``setup_changes`` (the numpy step: a nominal model has no compiled kernel)."""
    lp = study.loop
    setup = dataclasses.replace(lp.setup, **setup_changes)
    setup = setup.with_settings(setup.settings.replace(backend="numpy"))
    return dataclasses.replace(study, loop=dataclasses.replace(lp, setup=setup))


def counterfactuals(study, nominal_input) -> dict:
    """The studies that rerun a draw with the nominal Jacobian as the DEN, and with ``nominal_input`` as the lifted
    model (``ffsr.learn.nominal``)."""
    setup = study.loop.setup
    return {NOMINAL_JACOBIAN: _with(study, jacobian=NominalJacobian(setup.nominal)),
            NOMINAL_INPUT: _with(study, lifted={**setup.lifted, NOMINAL_INPUT: nominal_input})}


def cause(uses_model: bool, jacobian_good: bool, input_good: bool) -> str:
    if not uses_model or not (jacobian_good or input_good):
        return "the method"
    if jacobian_good and input_good:
        return "either model"
    return "the DEN" if jacobian_good else "the lifted model"


def diagnose(study, episode: int, method: str, others: dict) -> dict:
    """One episode of ``method`` (on ``controller.model``) rerun with its diagnostics (module docstring); ``others``:
    :func:`counterfactuals`. A rerun that raises is the outcome ``faulted``."""
    lp, setup, tol = study.loop, study.loop.setup, study.mc.success_tolerance
    draw = study.draw(episode)
    variant = Variant(method, method, setup.settings.model)
    row: dict = {"variant": method, "episode": episode, "kind": draw.kind}
    try:
        run = study.run(draw, variant)
    except FAULTS as e:
        return row | {"outcome": "faulted", "reason": str(e)}
    r, m = run.result, run.metrics
    e = ee_error(r)
    t = r.t - r.t[0]
    at_limit = saturated(r, lp.plant.torque_limit).any(axis=1)
    reach = np.flatnonzero(e < SETTLE_BAND)
    what = outcome_of(m, tol)
    onset = None
    steps = np.arange(len(e))
    if what == "lost":
        onset = int(np.flatnonzero((steps >= reach[0]) & (e > LOST_FACTOR * tol))[0])
    elif what == "saturated":   # the first torque at the limit after the reach, else the first at all
        late = np.flatnonzero(at_limit & (steps >= (reach[0] if len(reach) else 0)))
        onset = int(late[0] if len(late) else np.flatnonzero(at_limit)[0])
    theta0, theta_range = np.asarray(lp.plant.theta0, float), np.asarray(lp.theta_range, float)
    excursion = box_excursion(r.theta[:, 0], theta0, theta_range)
    v = draw.variation()
    plant = build_model(plant_robot(setup.nominal, lp.plant, (v.mass_scales, v.inertia_scales)))
    data = plant.createData()
    q = r.q_of(0)
    den = np.full(len(q), np.nan)
    for k in list(range(0, len(q), EVERY)) + ([onset] if onset is not None else []):
        J = generalized_jacobian(plant, data, q[k])
        den[k] = np.linalg.norm(setup.jacobian.psi(q[k][3:7], q[k][7:]) - J) / np.linalg.norm(J)
    lifted = setup.lifted[setup.settings.model]
    x = np.concatenate([r.theta[:, 0], r.dtheta[:, 0]], axis=1)
    z = np.array([lifted.lift(xk) for xk in x])
    pred = np.array([lifted.C @ (lifted.A @ z[k] + lifted.input_matrix(z[k]) @ r.u[k, 0]) for k in range(len(x) - 1)])
    one_step = np.linalg.norm(pred - x[1:], axis=1)
    rates = np.abs(r.dtheta[:, 0])
    second = max(1, int(round(1.0 / lp.plant.dt)))
    row |= {"outcome": what, "rmse": m["rmse"], "final_error": m["final_error"], "isci": m["isci"],
            "reach_time": m["reach_time"], "onset_time": float(t[onset]) if onset is not None else np.nan,
            "saturation_share": float(np.mean(saturated(r, lp.plant.torque_limit))),
            "saturation_final": m["saturation_final"],
            "qp_failures": m["qp_failures"],
            "box_excursion_onset": float(excursion[onset]) if onset is not None else np.nan,
            "box_excursion_max": float(excursion.max()),
            "target_box_excursion": float(box_excursion(draw.target_theta, theta0, theta_range)),
            "den_error_onset": float(den[onset]) if onset is not None else np.nan,
            "den_error_max": float(np.nanmax(den)),
            "lifted_error_before_onset": (float(one_step[max(0, onset - second):max(1, onset)].mean())
                                          if onset is not None else np.nan),
            "lifted_error_max": float(one_step.max()),
            "rate_max": float(rates.max()), "rate_joint": int(np.unravel_index(rates.argmax(), rates.shape)[1]) + 1}
    good = {}
    for name, other in others.items():
        model = NOMINAL_INPUT if name == NOMINAL_INPUT else other.loop.setup.settings.model
        try:
            rerun = other.run(draw, Variant(method, method, model))
            row[f"{name}_outcome"], row[f"{name}_final_error"] = outcome_of(rerun.metrics, tol), rerun.metrics["final_error"]
        except FAULTS:
            row[f"{name}_outcome"], row[f"{name}_final_error"] = "faulted", np.nan
        good[name] = row[f"{name}_outcome"] in GOOD_OUTCOMES
    uses = setup.specs[method].uses_model
    row["cause"] = cause(uses, good.get(NOMINAL_JACOBIAN, False), good.get(NOMINAL_INPUT, False)) \
        if what in BAD_OUTCOMES else ""
    return row
