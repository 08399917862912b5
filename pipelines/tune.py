"""Stage `tune` (docs/tuning.md): ``python -m pipelines.tune controller=<name>``, one controller's gains tuned with the
budget every controller gets.

A seeded Optuna study (``tune.sampler``) over the gains the controller declares (``ffsr.tuning.space``: the ranges
live with its settings, so a plug-in is tunable as it is), ``tune.trials`` trials, trial 0 its configured (the
paper's) gains; each trial runs ``tune.draws`` closed-loop episodes on the tuning draws, on training seed 0's models,
and scores them with the one objective (``ffsr.tuning.objective``). The study lives in Optuna's journal file under
out_dir/.cache/tuning/<key>/ (or the RDB of ``tune.storage``): a rerun continues it. Writes
out_dir/tuning/<controller>/{best.yaml (what controller.gains=tuned sets), trials.csv, importance.csv,
study.journal (open it with optuna-dashboard), provenance.json, curve.png, importance.png}.
"""
from __future__ import annotations

import logging
import re
import shutil
from functools import partial
from pathlib import Path

import pandas as pd
import yaml
from omegaconf import DictConfig, OmegaConf

from ffsr import artifacts, plots
from ffsr.config import ConfigError, MCSettings, TuneSettings
from ffsr.io import atomic_dir, config_hash, write_json
from ffsr.studies.draws import TargetSampler
from ffsr.tuning import space as search
from ffsr.tuning import study as tuning
from pipelines._app import entry, launch, plain, settings
from pipelines._study import StudyStage

log = logging.getLogger(__name__)
NOT_HASHED = ("trials", "workers", "storage")   # how long and where the study runs: it continues under the same key
MC_KEYS = ("duration", "success_tolerance", "success_window", "draws", "targets")


def problem_of(cfg: DictConfig) -> tuple[StudyStage, tuning.TuningProblem, TuneSettings]:
    """The stage's closed loop and its tuning problem; one-line errors for a config that cannot be tuned."""
    tune, mc = settings(cfg, TuneSettings, MCSettings)
    st = StudyStage.of(cfg)
    setup = st.loop.setup
    if len(setup.specs) != 1:
        raise ConfigError(f"controller.methods: the tuning stage tunes one controller (controller=<name>), got "
                          f"{list(setup.specs)}")
    if setup.settings.gains != "paper":
        raise ConfigError("controller.gains: a study starts from the configured gains (controller.gains=paper)")
    (method, spec), = setup.specs.items()
    space = search.gains(spec, setup.settings, setup.plugin_settings.get(method), tune.ranges)

    def build(changes):
        try:
            setup.settings_of(method, setup.settings, changes)
        except TypeError as e:
            raise ConfigError(str(e)) from None
    search.check_bounds(space, build)
    lp = st.loop
    sampler = TargetSampler(lp.robot, lp.plant, lp.theta_range, mc.targets, (0.0, mc.targets.box_fraction))
    draws = tuning.tuning_draws(sampler, lp, mc, tune.draws)
    return st, tuning.TuningProblem(lp, method, space, draws, mc), tune


def key_inputs(cfg: DictConfig, st: StudyStage) -> dict:
    node = plain(cfg, "tune")
    mc = plain(cfg, "mc")
    return st.inputs(Path(tuning.__file__), {"tune": {k: v for k, v in node.items() if k not in NOT_HASHED},
                                             "mc": {k: mc[k] for k in MC_KEYS}})


def _worker(cfg: dict, storage: str, name: str, ready) -> None:
    """One worker process of a parallel study (tune.workers > 1): the problem built again, the other workers waited
    for (``ready``, a barrier), then its trials (with the stage's progress lines)."""
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s][%(name)s][%(levelname)s] - %(message)s")
    c = OmegaConf.create(cfg)
    _, problem, tune = problem_of(c)
    ready.wait()
    tuning.run_trials(problem, storage, name, tune)


def without_password(url: str) -> str:
    """An RDB URL with its password masked (provenance and logs are outputs)."""
    return re.sub(r"(://[^:/@]+:)[^@]*@", r"\1***@", url)


def best_yaml(method: str, best: pd.Series, paper: float, space, tune: TuneSettings) -> str:
    gains = dict(search.changes(space, {g.name: best[g.name] for g in space}))
    doc = {"controller": method, "trial": int(best.trial), "objective": float(best.objective),
           "paper_objective": float(paper), "trials": tune.trials, "draws": tune.draws,
           "params": {g.name: (int(best[g.name]) if g.kind == "integer" else float(best[g.name])) for g in space},
           "gains": gains}
    return (f"# {method}'s tuned gains: what controller.gains=tuned sets (docs/tuning.md). Written by\n"
            f"# python -m pipelines.tune controller={method}; `params` are the study's (an array gain's: its scale).\n"
            + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=120))


def run(cfg: DictConfig) -> dict:
    st, problem, tune = problem_of(cfg)
    method = problem.method
    key = config_hash(key_inputs(cfg, st))
    store = tune.storage or str(artifacts.store_dir(st.out, "tuning", key) / "study.journal")
    name = f"{method}-{key}"   # a shared RDB holds every study: the key tells them apart
    log.info("tune %s: %d gains (%s), %d trials of %d draws, %s sampler seed %d; study %s in %s", method,
             len(problem.space), ", ".join(g.name for g in problem.space), tune.trials, tune.draws, tune.sampler,
             tune.sampler_seed, name, without_password(store))
    worker = partial(_worker, plain(cfg), store, name)
    study = tuning.optimize(problem, store, name, tune, worker, alone=not tune.storage)
    table = tuning.trials_table(study, problem, tune.trials)
    best = tuning.best_trial(table)
    paper = float(table.objective.iloc[0])
    importance = tuning.importances(study, tune.trials)
    label = st.loop.setup.specs[method].label
    with atomic_dir(artifacts.tuning_dir(st.out, method)) as d:
        (d / "best.yaml").write_text(best_yaml(method, best, paper, problem.space, tune))
        table.to_csv(d / "trials.csv", index=False, float_format="%.8g")
        pd.DataFrame({"parameter": list(importance), "importance": list(importance.values())}).to_csv(
            d / "importance.csv", index=False, float_format="%.6g")
        if "://" not in store:
            shutil.copyfile(store, d / "study.journal")
        write_json(d / "provenance.json", {"store_key": key, "study": name, "storage": without_password(store),
                                           "controller": method,
                                           "tune": plain(cfg, "tune") | {"storage": without_password(tune.storage)},
                                           "mc": {k: plain(cfg, "mc")[k] for k in MC_KEYS},
                                           "gains": [g.__dict__ for g in problem.space],
                                           "tuning_draws": [d_.episode for d_ in problem.draws],
                                           **st.loop.setup.describe()})
        plots.tuning_curve(d / "curve.png", table, label)
        plots.tuning_importance(d / "importance.png", importance, label)
    start = "the paper's gains" if st.loop.setup.specs[method].paper_column is not None else "its configured gains"
    print(f"{label}: objective {paper:.4f} at {start}, {best.objective:.4f} at trial {int(best.trial) + 1} "
          f"of {len(table)} ({(table.state == 'fail').sum()} failed)")
    return {"table": table, "best": best, "importance": importance}


main = entry(run, "tune")

if __name__ == "__main__":
    launch(main, "tune")
