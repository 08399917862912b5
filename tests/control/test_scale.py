"""The paper-scale reconstruction (ffsr/scale.py) recovers a start and a length it was given, and the report's check
of a case variant against it (ffsr/report/scale.py)."""
import numpy as np
import pytest

from ffsr.cases import run_controller
from ffsr.config import CaseSettings
from ffsr.metrics import ee_error
from ffsr.references import EEPath
from ffsr.report import scale as report_scale
from ffsr.scale import RayPoint, final_configuration, no_bracket, reconstruct, steps_to
from tests.conftest import group


def test_steps_to_is_the_first_step_count_whose_rmse_reaches_the_target():
    e = np.r_[np.full(10, 1.0), np.zeros(90)]
    assert steps_to(e, 0.5) == 40 and steps_to(e, 1.0) == 1 and steps_to(np.ones(5), 0.5) is None


def test_the_rule_recovers_the_start_and_length_of_a_run_it_is_given(setup, uncertain_plant):
    """Take TFO-MPC's own RMSE and ITSE from the start s = 1.6 over 300 steps as "the paper's": the rule, searching
    s in [1, 2.5], finds s = 1.6 and the 300 steps again (to its bisection's resolution)."""
    case = group(CaseSettings, "control_case1").replace(duration=6.0)
    theta_f = final_configuration(setup, uncertain_plant, case, "tfo_mpc")
    start = theta_f + 1.6 * (np.asarray(case.theta0) - theta_f)
    e = ee_error(run_controller(setup, uncertain_plant, EEPath.from_case(case), start, 3.0, "tfo_mpc").result)
    n = 300
    rmse, itse = float(np.sqrt(np.mean(e[:n] ** 2))), float(np.sum(np.arange(n) * e[:n] ** 2))
    rec = reconstruct(setup, uncertain_plant, case, "tfo_mpc", rmse, itse, [1.0, 2.5], 20.0, 0.05, 10)
    assert rec.found is not None, rec.why
    assert rec.found.s == pytest.approx(1.6, abs=0.01) and rec.found.steps == pytest.approx(n, abs=3)
    assert rec.found.itse == pytest.approx(itse, rel=0.02)


def _at(s, itse, outcome="success", steps=100):
    return RayPoint(s, np.zeros(6), 0.1 * s, steps, itse, 0.1, outcome, 0.0)


def test_without_a_bracket_the_rule_says_which_way_the_paper_lies():
    assert no_bracket([_at(1, 10), _at(2, 50), _at(3, np.nan, "lost", None)], 100).startswith(
        "the largest ITSE of a usable start is 50 (s = 2, 0.20 m), below the paper's 100; farther starts s = 3: lost, "
        "RMSE above the paper's")
    assert no_bracket([_at(1, 200), _at(2, 300)], 100).startswith("every usable start's ITSE is above the paper's 100")
    assert no_bracket([_at(1, 50), _at(2, np.nan, "saturated"), _at(3, 300)], 100).startswith(
        "usable starts lie on both sides of the paper's ITSE 100, but a start between them is not usable: s = 2")
    assert no_bracket([_at(1, np.nan, "far", None)], 100).startswith("no start of the ray reaches")


def test_a_variant_away_from_the_reconstruction_is_flagged():
    entry = {"found": True, "theta0": [0.1] * 6, "duration_s": 11.46}
    at = {"case": {"theta0": [0.1] * 6, "duration": 11.46}}
    assert report_scale.check(entry, at) == ""
    off = {"case": {"theta0": [0.1] * 5 + [0.2], "duration": 11.46}}
    assert report_scale.check(entry, off).startswith("it runs from a start 0.1 rad")
    fallback = {"found": False, "why": "x", "fallback": {"theta0": [0.1] * 6, "duration_s": 40.0}}
    assert report_scale.check(fallback, {"case": {"theta0": [0.1] * 6, "duration": 40.0}}) == ""
    assert report_scale.check({"found": False, "why": "x"}, None) == ""
