"""One controller's tuning study on Optuna: each trial a batch of closed-loop episodes on the tuning draws.

The tuning draws come from the Monte Carlo's distributions (``mc.draws``, ``mc.targets``) with a stream of their own
(``TUNE_STREAM``), so no Monte Carlo evaluation draw is a tuning draw. Trial 0 is the configured (the paper's) gains,
enqueued, so the best is never worse than the paper's on these draws. Each trial's sampler is seeded by
``tune.sampler_seed`` and the trial's number: the study one process runs is the same, trial by trial, whether it ran
at once or was interrupted and resumed (a trial left running by a killed run is run again with its parameters). A
trial whose episodes meet a numerical fault, or that raises one, is recorded as failed and counts in the budget.
With ``tune.workers`` > 1 several processes share the storage (``constant_liar`` keeps them apart); the study then
depends on their timing, and only trials numbered below the budget are counted (docs/tuning.md).
"""
from __future__ import annotations

import logging
import multiprocessing as mp
import os
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ffsr.config import MCSettings, TuneSettings
from ffsr.io import InputDataError
from ffsr.metrics import reached
from ffsr.studies.draws import EpisodeDraw, TargetSampler, draw_episode
from ffsr.study.lockstep import ClosedLoop, LockstepRobot
from ffsr.tuning.objective import episode_cost
from ffsr.tuning.space import Gain, changes

log = logging.getLogger(__name__)
TUNE_STREAM = 0x5455   # "TU": apart from the Monte Carlo's evaluation draws [seed, MC_STREAM, episode]
ATTRS = ("success_rate", "rmse_mean", "itse_mean", "isci_mean")
WORKER = f"{os.uname().nodename}:{os.getpid()}"   # which process ran a trial (user attribute "worker")
BEYOND = "beyond_budget"   # a trial a parallel worker started after the budget was taken: no trial of the study


class TrialFault(RuntimeError):
    """A trial's gains made an episode's numbers non-finite (or its controller raised)."""


def tuning_draws(sampler: TargetSampler, loop: ClosedLoop, mc: MCSettings, n: int) -> list[EpisodeDraw]:
    """The first ``n`` tuning draws [seed, TUNE_STREAM, i]."""
    return [draw_episode(sampler, loop.plant, mc, loop.seed, i, stream=TUNE_STREAM) for i in range(n)]


@dataclass
class TuningProblem:
    """Controller ``method`` on ``controller.model`` over ``draws``; ``space`` its gains."""

    loop: ClosedLoop
    method: str
    space: list[Gain]
    draws: list[EpisodeDraw]
    mc: MCSettings

    def distributions(self) -> dict:
        return {g.name: g.distribution() for g in self.space}

    def start(self) -> dict:
        """The parameters of the configured gains (trial 0)."""
        return {g.name: g.start for g in self.space}

    def episodes(self, params: dict) -> pd.DataFrame:
        """One row per draw at the point ``params``: its metrics, cost and fault ('' if none)."""
        lp, mc = self.loop, self.mc
        change = changes(self.space, params)
        run = lp.lockstep([LockstepRobot(d.variation(), d.theta0, d.path(), self.method, lp.setup.settings.model,
                                         changes=change) for d in self.draws], mc.duration)
        rows = []
        for i, d in enumerate(self.draws):
            m, reason = run.metrics(i, lp.plant.dt, mc.success_window)
            ok = not reason and bool(reached(m["final_error"], mc.success_tolerance))
            rows.append({"draw": d.episode, "kind": d.kind, "fault": reason, "success": ok,
                         **{k: m.get(k, np.nan) for k in ("rmse", "itse", "isci", "initial_error", "final_error")},
                         "cost": np.nan if reason else episode_cost(m["rmse"], m["initial_error"], m["final_error"],
                                                                    ok)})
        return pd.DataFrame(rows)

    def evaluate(self, params: dict) -> tuple[float, dict]:
        """The objective at ``params`` and the trial's attributes; TrialFault where an episode faulted."""
        with np.errstate(all="ignore"):
            rows = self.episodes(params)
        faults = rows.fault[rows.fault != ""]
        if len(faults):
            raise TrialFault(f"{len(faults)} of {len(rows)} draws faulted, first: draw {rows.draw[faults.index[0]]}: "
                             f"{faults.iloc[0]}")
        value = float(rows.cost.mean())
        if not np.isfinite(value):
            raise TrialFault(f"objective {value}")
        return value, {"success_rate": float(rows.success.mean()), "rmse_mean": float(rows.rmse.mean()),
                       "itse_mean": float(rows.itse.mean()), "isci_mean": float(rows.isci.mean())}


def sampler_for(tune: TuneSettings, number: int):
    """Trial ``number``'s sampler, seeded by the study's seed and the number."""
    import optuna

    seed = int(np.random.SeedSequence([tune.sampler_seed, number]).generate_state(1)[0])
    if tune.sampler == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    return optuna.samplers.TPESampler(seed=seed, n_startup_trials=tune.startup_trials, constant_liar=True)


def counted(study, budget: int) -> list:
    """The finished trials of the budget: the first ``budget`` by number, a parallel worker's trial started beyond the
    budget (``BEYOND``) left out."""
    import optuna

    done = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL)
    return [t for t in started(study)[:budget] if t.state in done]


def started(study) -> list:
    """The study's trials that started (the enqueued paper's trial still waiting is not), by number, a trial started
    beyond the budget (``BEYOND``) left out."""
    import optuna

    return sorted((t for t in study.get_trials(deepcopy=False) if not t.user_attrs.get(BEYOND)
                   and t.state != optuna.trial.TrialState.WAITING), key=lambda t: t.number)


def _tell(study, problem: TuningProblem, trial, budget: int, t0: float) -> None:
    """Evaluate ``trial`` (an ``optuna.Trial``) and finish it, with one progress line."""
    import optuna

    params = {g.name: trial.params[g.name] for g in problem.space}
    wall = time.perf_counter()
    trial.set_user_attr("worker", WORKER)
    try:
        value, attrs = problem.evaluate(params)
    except Exception as e:   # a numerical fault, or a controller that raises at these gains: failed, not retried
        trial.set_user_attr("reason", f"{type(e).__name__}: {e}")
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
        log.warning("tune %s: trial %d/%d failed: %s", problem.method, trial.number + 1, budget, e)
        return
    for k, v in attrs.items():
        trial.set_user_attr(k, v)
    trial.set_user_attr("wall_s", time.perf_counter() - wall)
    study.tell(trial, value)
    best = min((t for t in counted(study, budget) if t.value is not None), key=lambda t: (t.value, t.number))
    log.info("tune %s: trial %d/%d: objective %.4f, success %.0f%% (best %.4f, trial %d), %.1f s; %.0f s in all",
             problem.method, trial.number + 1, budget, value, 100 * attrs["success_rate"], best.value, best.number + 1,
             time.perf_counter() - wall, time.perf_counter() - t0)


def open_study(storage, name: str):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(storage=storage, study_name=name, direction="minimize", load_if_exists=True)


def storage_of(where: str | Path):
    """An RDB URL as Optuna takes it; a path: Optuna's journal file there (``JournalFileBackend``, locked for many
    processes)."""
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    text = str(where)
    if "://" in text:
        return text
    Path(text).parent.mkdir(parents=True, exist_ok=True)
    return JournalStorage(JournalFileBackend(text))


def run_trials(problem: TuningProblem, storage, name: str, tune: TuneSettings) -> None:
    """This process's trials until the study holds ``tune.trials`` finished ones."""
    import optuna

    study = open_study(storage_of(storage), name)
    t0 = time.perf_counter()
    while True:
        if len(started(study)) >= tune.trials:
            return
        study.sampler = sampler_for(tune, len(study.trials))
        trial = study.ask(problem.distributions())
        if len([t for t in started(study) if t.number < trial.number]) >= tune.trials:
            trial.set_user_attr(BEYOND, True)   # another worker took the last one
            study.tell(trial, state=optuna.trial.TrialState.FAIL)
            return
        _tell(study, problem, trial, tune.trials, t0)


def optimize(problem: TuningProblem, storage: str | Path, name: str, tune: TuneSettings, worker=None,
             alone: bool = True):
    """Run the study ``name`` on ``storage`` to its budget: trial 0 the configured gains (enqueued on a new study), a
    trial left running by an interrupted run run again where this process is the study's only one (``alone``: the
    local journal; on a shared RDB another worker may be running it), then ``tune.workers`` processes (``worker``: a
    picklable callable of a barrier that builds the problem in a fresh process, waits at the barrier and calls
    :func:`run_trials`). Returns the study."""
    import optuna

    study = open_study(storage_of(storage), name)
    if not study.trials:
        study.enqueue_trial(problem.start(), skip_if_exists=True)
    t0 = time.perf_counter()
    if alone:   # nothing else runs this study: a trial left running is a killed run's
        for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
            log.info("tune %s: trial %d was left running; running it again", problem.method, t.number + 1)
            _tell(study, problem, optuna.trial.Trial(study, t._trial_id), tune.trials, t0)
    if tune.workers <= 1 or worker is None:
        run_trials(problem, storage, name, tune)
    else:
        ctx = mp.get_context("spawn")
        ready = ctx.Barrier(tune.workers)   # every worker has built its problem: they start their trials together
        procs = [ctx.Process(target=worker, args=(ready,)) for _ in range(tune.workers)]
        for p in procs:
            p.start()
        for p in procs:
            p.join()
        bad = [p.exitcode for p in procs if p.exitcode]
        if bad:
            raise RuntimeError(f"tune: {len(bad)} of {len(procs)} workers exited with status {bad}")
    return open_study(storage_of(storage), name)


def trials_table(study, problem: TuningProblem, budget: int) -> pd.DataFrame:
    """The budget's trials in order: state, objective, the running best, every parameter and setting attribute (no
    clock: the same bytes on every sequential run)."""
    rows, best = [], np.inf
    for t in sorted(counted(study, budget), key=lambda t: t.number):
        value = np.nan if t.value is None else float(t.value)
        best = min(best, value) if np.isfinite(value) else best
        rows.append({"name": f"trial{t.number + 1:03d}", "trial": t.number, "state": t.state.name.lower(), "objective": value, "best_so_far": best,
                     **{k: t.user_attrs.get(k, np.nan) for k in ATTRS}, "reason": t.user_attrs.get("reason", ""),
                     **{g.name: t.params.get(g.name, np.nan) for g in problem.space}})
    return pd.DataFrame(rows)


def best_trial(table: pd.DataFrame) -> pd.Series:
    """The lowest objective (the earliest trial on a tie: the paper's wins a tie)."""
    ok = table[table.state == "complete"]
    if ok.empty:
        raise InputDataError(f"tune: every trial failed, the paper's gains too (trial 1: {table.reason.iloc[0]})")
    return ok.sort_values(["objective", "trial"], kind="stable").iloc[0]


def importances(study, budget: int) -> dict[str, float]:
    """Optuna's PED-ANOVA importance of each parameter over the finished trials (empty with fewer than two): how much
    the parameter's distribution among the best trials differs from its distribution over all (no model is fitted, so
    it needs no scikit-learn and is the same on every run)."""
    import optuna

    complete = [t for t in counted(study, budget) if t.state == optuna.trial.TrialState.COMPLETE]
    if len(complete) < 2:
        return {}
    study = optuna.create_study(direction="minimize")   # the budget's trials alone, in memory
    study.add_trials(complete)
    evaluator = optuna.importance.PedAnovaImportanceEvaluator()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out = dict(optuna.importance.get_param_importances(study, evaluator=evaluator, normalize=True))
        except (RuntimeError, ValueError) as e:   # e.g. every trial at one point
            log.warning("tune: no parameter importances (%s)", e)
            return {}
    if any("select the same set of trials" in str(w.message) for w in caught):
        log.info("tune: too few trials to tell the best from the rest: no parameter importances")
        return {}   # the best decile is every trial: the importances would be equal by construction
    return out
