"""What the study stages share with Hydra: the closed loop a study runs on, the inputs that name its store, and
the provenance its outputs keep (the runner itself is ``ffsr.study.runner``)."""
from __future__ import annotations

import inspect
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from ffsr import artifacts
from ffsr.backend import BackendChoice
from ffsr.backend import resolve as resolve_backend
from ffsr.cases import load_setup
from ffsr.config import DataGenSettings, PlantSettings, RobotParams, StageSettings, StudyRunSettings, TrainSeedSettings
from ffsr.control.registry import ControllerSettings
from ffsr.study.lockstep import ClosedLoop
from ffsr.study.runner import Study, StudyRun, hashed_node, run_study
from ffsr.study.store import made_from
from pipelines._app import plain, settings
from pipelines._plugins import run_plugins


@dataclass
class StudyStage:
    """A study stage's common inputs: out_dir, the settings every closed loop needs, the loop and the plug-ins;
    ``root``, where its outputs go (out_dir, or out_dir/seeds/seed<k> for training seed k's models; under
    out_dir/tuned/ with the tuned gains)."""

    cfg: DictConfig
    out: Path
    stage: StageSettings
    loop: ClosedLoop
    plugins: object
    backend: BackendChoice
    train_seed: int = 0

    @property
    def root(self) -> Path:
        return artifacts.seed_root(self.out, self.train_seed, self.loop.setup.settings.gains)

    @classmethod
    def of(cls, cfg: DictConfig, methods=None, methods_key: str = "controller.methods", extra_models=()) -> "StudyStage":
        stage, robot, plant, gen, ctrl = settings(cfg, StageSettings, RobotParams, PlantSettings, DataGenSettings,
                                                  ControllerSettings)
        seed = settings(cfg, TrainSeedSettings).seed if "train" in cfg else 0
        out = Path(stage.out_dir)
        plugins = run_plugins(cfg)
        setup = load_setup(out, robot, ctrl, plugins, methods=methods, methods_key=methods_key,
                           extra_models=extra_models, train_seed=seed)
        setup, backend = resolve_backend(setup, plant)
        return cls(cfg, out, stage, ClosedLoop(robot, plant, gen.excitation.theta_range, stage.seed, setup), plugins,
                   backend, seed)

    def inputs(self, entry: Path, nodes: dict) -> dict:
        """Everything that decides a closed-loop study's numbers, hashed into its store's key: the seed, robot, sim,
        controller and plug-in nodes (with the tuned gains), ``nodes``, and what ``made_from`` names (the model files,
        the code from ``entry``)."""
        controller = plain(self.cfg, "controller")
        controller.pop("backend")   # decides no number once the compiled step passed its self-check (ffsr/backend.py)
        if self.backend.key is not None:
            controller["backend"] = self.backend.key
        node = OmegaConf.select(self.cfg, "plugins")
        plugins = OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else {}
        return {"seed": self.stage.seed, **{k: plain(self.cfg, k) for k in ("robot", "sim")}, "controller": controller,
                **({"plugins": plugins} if plugins else {}), **tuned_gains(self.loop.setup), **nodes,
                **made_from(self.loop.setup, self.out, entry, self.plugins.sources)}

    def run(self, study: Study, own: str, run: StudyRunSettings, also: dict | None = None) -> tuple[StudyRun, dict]:
        """Run ``study`` (its settings node ``own``; ``also``: other nodes that decide its numbers); the run, and the
        provenance of its outputs (the inputs, the full node, the store's key, the controllers' and models' labels)."""
        node = plain(self.cfg, own)
        inputs = self.inputs(Path(inspect.getfile(type(study))), {**(also or {}), own: hashed_node(node, study)})
        result = run_study(study, self.out, inputs, run)
        return result, inputs | {own: node, "store_key": result.key, "controller_backend": self.backend.runs,
                                 "controller_backend_choice": self.backend.describe(),
                                 **({"train_seed": self.train_seed} if self.train_seed else {}),
                                 **self.loop.setup.describe()}


def draws_node(cfg: DictConfig) -> dict:
    """What of the mc node decides a capture episode (the capture and adaptation stages): its draws and targets."""
    mc = plain(cfg, "mc")
    return {"mc": {k: mc[k] for k in ("draws", "targets")}}


def tuned_gains(setup) -> dict:
    """What the store keys and provenance keep of the tuned gains: {"tuned_gains": {controller: {key: value}}}, or
    nothing with the paper's (``controller.gains=paper``)."""
    return {"tuned_gains": {m: dict(c) for m, c in setup.tuned.items()}} if setup.tuned else {}
