"""The study runner and what every study leans on: the store resumes only what is missing, shards partition the
units, a fault in one robot of a lockstep batch stops that robot alone, the robustness map's cells share their
draws but for their own axis, and the report's sentences turn exactly at their thresholds."""
import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import pandas as pd
import pytest

from ffsr.config import MAP_AXES, DataGenSettings, MCSettings, PlantSettings, RobustnessSettings, StudyRunSettings
from ffsr.interfaces import ReferenceSample
from ffsr.report.capture import recovery_text
from ffsr.report.robustness import breakdown_lines
from ffsr.studies import robustness
from ffsr.studies.monte_carlo import MonteCarlo
from ffsr.study import store
from ffsr.study.lockstep import ClosedLoop, LockstepRobot, run_lockstep
from ffsr.study.runner import chunks, run_study
from tests.stage_utils import group


@dataclass
class Counting:
    """A toy study: unit u's row is u itself; it remembers what it ran."""

    n: int
    ran: list = field(default_factory=list)
    name: ClassVar[str] = "toy"
    not_hashed: ClassVar[tuple] = ()

    @property
    def units(self) -> int:
        return self.n

    def draw(self, unit: int) -> int:
        return unit

    def rows(self, chunk):
        self.ran += chunk
        return {u: [{"unit": u, "x": float(u)}] for u in chunk}


@dataclass
class BlasThreads(Counting):
    """A toy study whose rows say how many threads its process's BLAS runs."""

    def rows(self, chunk):
        from threadpoolctl import threadpool_info

        threads = max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
        return {u: [{"unit": u, "threads": threads}] for u in chunk}


def run_settings(**changes) -> StudyRunSettings:
    base = dict(batch=2, workers=1, shard=-1, num_shards=1, confidence=0.95, bootstrap_resamples=100)
    return StudyRunSettings(**(base | changes))


def test_shards_partition_the_units_and_chunks_feed_every_worker():
    shards = [store.shard_units(10, k, 4) for k in range(4)]
    assert sorted(sum(shards, [])) == list(range(10)) and store.shard_units(10, -1, 4) == list(range(10))
    assert chunks(list(range(25)), 10, 1) == [list(range(10)), list(range(10, 20)), list(range(20, 25))]
    assert chunks(list(range(6)), 10, 2) == [[0, 1, 2], [3, 4, 5]]    # two workers: two jobs
    assert chunks([3, 7], 1, 4) == [[3], [7]] and chunks([], 5, 2) == []


def test_the_runner_resumes_only_missing_units_and_merges_shards(tmp_path):
    study = Counting(5)
    first = run_study(study, tmp_path, {"a": 1}, run_settings())
    assert first.computed == 5 and list(first.frame.x) == [0.0, 1.0, 2.0, 3.0, 4.0]
    store.unit_file(first.store, 3).unlink()
    (first.store / ".episode_00004.parquet.tmp-killed").write_text("partial")   # a killed writer's leftover
    again = run_study(study, tmp_path, {"a": 1}, run_settings())
    assert again.computed == 1 and study.ran == [0, 1, 2, 3, 4, 3] and list(again.frame.x) == list(first.frame.x)
    other = run_study(Counting(5), tmp_path, {"a": 2}, run_settings(shard=1, num_shards=2))   # another key: a new store
    assert other.store != first.store and other.frame is None and other.units == [1, 3] and other.computed == 2


@pytest.fixture(scope="module")
def loop(robot, setup):
    return ClosedLoop(robot, group(PlantSettings, "monte_carlo"), group(DataGenSettings, "monte_carlo").excitation.theta_range,
                      0, setup)


class NaNAfter:
    """A reference whose target turns NaN after ``t`` [s]: the controller's QP data, then its torque, go non-finite."""

    def __init__(self, inner, t: float):
        self.inner, self.t = inner, t

    def reset(self, m):
        self.inner.reset(m)

    def sample(self, m):
        r = self.inner.sample(m)
        return ReferenceSample(p=r.p * np.nan) if m.t > self.t else r


def test_the_workers_run_blas_on_the_pinned_single_thread(tmp_path):
    """A spawned worker inherits the pinned kernels (``ffsr.kernels``): its BLAS runs on one thread, as an in-process
    run's does, whatever the cores and the workers (the thread count changes a least-squares fit's bits)."""
    frame = run_study(BlasThreads(4), tmp_path, {}, run_settings(batch=1, workers=2)).frame
    assert frame["threads"].tolist() == [1] * 4


def test_a_fault_in_one_robot_of_a_lockstep_batch_stops_it_alone(loop):
    """Six robots (three Monte Carlo draws x two controllers) in lockstep, robot 2's reference faulting at 0.3 s: its
    series end there with its reason, and every other robot's series are bit for bit those of the batch without the
    fault (a batch's robots are independent, so these are their solo runs in the batched path)."""
    study = MonteCarlo(loop, group(MCSettings, "monte_carlo"))
    model = loop.setup.settings.model
    robots = [LockstepRobot(d.variation(), d.theta0, d.path(), m, model)
              for d in (study.draw(e) for e in range(3)) for m in ("tfo_mpc", "dk_fosmc")]
    faulty = robots.copy()
    faulty[2] = dataclasses.replace(robots[2], reference=NaNAfter(robots[2].reference, 0.3))
    clean, hit = run_lockstep(loop.setup, loop.plant, robots, 0.6), run_lockstep(loop.setup, loop.plant, faulty, 0.6)
    assert hit.result.faults[2] and not any(hit.result.faults[i] for i in range(6) if i != 2)
    k = int(np.argmax(np.isnan(hit.result.theta[:, 2, 0])))
    assert 0.3 < hit.result.t[k] <= 0.32 and np.isnan(hit.result.ee[k:, 2]).all()
    for i in (0, 1, 3, 4, 5):
        a, b = clean.result.robot(i), hit.result.robot(i)
        for name in ("theta", "dtheta", "ee", "u", "base_quat", "base_velocity", "base_omega"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (i, name)
    assert hit.metrics(2, loop.plant.dt, 0.1) == ({}, hit.result.faults[2])


@pytest.fixture(scope="module")
def rmap(loop):
    s = group(RobustnessSettings, "robustness")
    return robustness.RobustnessMap(loop, s)


def neighbours(s: RobustnessSettings):
    """Pairs of sweep and heat-map cells that differ in exactly one axis."""
    cells = {c for _, c in robustness.sweep_cells(s)} | set(robustness.heatmap_cells(s))
    return [(a, b, axis) for a in cells for b in cells
            for axis in MAP_AXES if a != b and all(a.value(x) == b.value(x) for x in MAP_AXES if x != axis)]


def test_every_map_cell_draws_what_its_neighbours_draw_but_for_its_own_axis(rmap):
    """Common random numbers: episode e's start, disturbance phase, per-body uniforms and target are the same in two
    cells that differ in one axis, except what that axis changes (the scales through heavier or spread, the
    amplitude through the disturbance, the target through the placement)."""
    pairs = neighbours(rmap.s)
    assert {axis for _, _, axis in pairs} == set(MAP_AXES)
    for a, b, axis in pairs:
        for e in (0, 3):
            da, db = rmap.draw_cell(a, e), rmap.draw_cell(b, e)
            va, vb = da.variation, db.variation
            assert np.array_equal(da.theta0, db.theta0) and va.disturbance_phase == vb.disturbance_phase, (a, b)
            assert da.kind == db.kind
            if axis != "distance":
                assert all(np.array_equal(x, y) for x, y in zip(da.path, db.path)), (a, b, axis)
            u = lambda c, x: (x / c.heavier - 1.0) / c.spread if c.spread else None   # noqa: E731
            for sa, sb in ((va.mass_scales, vb.mass_scales), (va.inertia_scales, vb.inertia_scales)):
                if axis in ("disturbance", "distance"):
                    assert np.array_equal(sa, sb), (a, b, axis)
                elif axis == "heavier":
                    assert np.allclose(sa / a.heavier, sb / b.heavier, rtol=1e-15, atol=0), (a, b)
                elif a.spread and b.spread:
                    assert np.allclose(u(a, sa), u(b, sb), rtol=1e-12, atol=1e-15), (a, b)
            if axis != "disturbance":
                assert va.disturbance_amplitude == vb.disturbance_amplitude
            elif a.disturbance and b.disturbance:
                assert va.disturbance_amplitude / a.disturbance == pytest.approx(vb.disturbance_amplitude / b.disturbance,
                                                                                 rel=1e-15)


def _sweep(rates: list[float]) -> pd.DataFrame:
    return pd.DataFrame({"axis": "heavier", "value": [1.0, 2.0, 3.0][:len(rates)], "method": "m",
                         "success_rate": rates, "success_ci_low": rates, "success_ci_high": rates,
                         "n_failed": 0, "failure_reasons": ""})


def test_the_breakdown_sentence_turns_exactly_at_the_level():
    """A controller at exactly the level holds there; one below it, by the least step, has broken down."""
    at = breakdown_lines(_sweep([1.0, 0.9, 0.9]), {"m": "M"}, 0.9)[0]
    assert "at or above 90%" in at and "below" not in at
    just_below = breakdown_lines(_sweep([1.0, 0.9, np.nextafter(0.9, 0)]), {"m": "M"}, 0.9)[0]
    assert "below 90% from 3.0 on" in just_below


def test_the_recovery_sentence_says_never_in_words():
    assert recovery_text(np.inf, np.inf, np.inf) == "does not recover in most episodes"
    assert recovery_text(0.0, 0.0, 0.1).startswith("stays inside the band")
    assert recovery_text(1.06, 0.8, np.inf) == "recovers in 1.06 s [0.80 s, never]"


def _capture_row(change: float, p: float, pairs: int = 30, metric: str = "recovery_time") -> dict:
    return {"scenario": "capture", "condition": 20.0, "method": "tfo_mpc", "metric": metric, "pairs": pairs,
            "fixed_mean": 1.0, "adaptive_mean": 1.0 + change, "change": change, "change_ci_low": change - 0.01,
            "change_ci_high": change + 0.01, "p": 1e-6, "p_speedup": p, "p_within": 1.0, "never_fixed": 0,
            "never_adaptive": 0}


@pytest.mark.parametrize("change, p, pairs, holds", [
    (-0.3, 0.001, 30, True),              # exactly the target speed-up
    (np.nextafter(-0.3, 0), 0.001, 30, False),
    (-0.5, 0.01, 30, False),              # p against the target at the level: not below it
    (-0.5, np.nextafter(0.01, 0), 30, True),
    (-0.5, 0.001, 29, False),             # too few pairs
])
def test_the_capture_speedup_claim_turns_exactly_at_its_thresholds(change, p, pairs, holds):
    from types import SimpleNamespace

    from ffsr.report.adaptation import claims
    table = pd.DataFrame([_capture_row(change, p, pairs)])
    frame = pd.DataFrame({"scenario": "capture", "mass": 20.0, "method": "tfo_mpc", "arm": "fixed", "failed": False,
                          "peak_error": [0.02]})
    s = SimpleNamespace(methods=["tfo_mpc"], speedup_target=0.3, nominal_tolerance=0.05)
    c = claims(table, frame, {"tfo_mpc": "TFO-MPC"}, s, 0.01, 1.0, 20.0, None, 0.01)[0]
    assert c.holds is holds, c


def test_a_paired_test_at_the_level_is_not_significant():
    from ffsr.report.family import Family
    from ffsr.study.inference import Estimate
    from ffsr.study.stats import Comparison

    def family(p):
        c = Comparison("a", "b", "rmse", Estimate(-1.0, -2.0, -0.5, np.array([-1.0])), p, 10, 10,
                       Estimate(0.9, 0.8, 1.0, np.array([0.9])))
        return Family("f", 0.01, {("a", "b", "rmse"): c}, {("a", "b", "rmse"): p}, True, {})
    assert not family(0.01).better("a", "b", "rmse")
    assert family(np.nextafter(0.01, 0)).better("a", "b", "rmse") and not family(0.001).better("b", "a", "rmse")
