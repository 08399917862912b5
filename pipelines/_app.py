"""What every stage shares: typed settings from the composed config, one-line errors, exit code 2."""
from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path
from typing import Any, Callable

from omegaconf import DictConfig, ListConfig, OmegaConf

from ffsr.config import ConfigError, Settings, StageSettings, load
from ffsr.io import InputDataError, MissingInputError

log = logging.getLogger("ffsr")
CONF = Path(__file__).resolve().parent.parent / "conf"


def plain(cfg: DictConfig, key: str = "") -> Any:
    """Resolved plain-Python view of ``cfg`` (or of the node at dotted ``key``), the key named on failure."""
    node = OmegaConf.select(cfg, key) if key else cfg
    if node is None:
        raise ConfigError(f"{key}: missing")
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


def settings(cfg: DictConfig, *classes: type[Settings]):
    """The settings groups ``classes`` loaded from their nodes (``cls.KEY``) of the composed config."""
    out = tuple(load(cls, plain(cfg, cls.KEY)) for cls in classes)
    return out[0] if len(out) == 1 else out


# keys that moved: an override of the old key ends in one line naming the new one
RENAMED = {
    "controller.dkn_d": "controller.model (e.g. controller.model=dkn_d30)",
    "controller.den_layers": "controller.jacobian (e.g. controller.jacobian=den_l3)",
    "mc.ablation.dkn_dims": "mc.ablation.models (e.g. mc.ablation.models=[dkn_d20,linear])",
    "mc.ablation.no_lifting": "mc.ablation.models (the no-lifting model is named linear)",
}


def hydra_error_line(e: Exception) -> str:
    """One line for what Hydra's composition rejects (it would print several and exit 1)."""
    from hydra.errors import ConfigCompositionException, MissingConfigException

    text = str(e).strip()
    if isinstance(e, MissingConfigException) and getattr(e, "missing_cfg_file", None) and "/" in e.missing_cfg_file:
        group, option = e.missing_cfg_file.rsplit("/", 1)
        return f"{group.replace('/', '.')}: unknown option {option!r} (choose: {', '.join(e.options or [])})"
    if isinstance(e, ConfigCompositionException) and text.startswith("Could not override '"):
        key = text.split("'")[1]
        if key in RENAMED:
            return f"{key}: renamed; use {RENAMED[key]}"
        return f"{key}: unknown key for this stage (see conf/ and docs/architecture.md)"
    return text.splitlines()[0]


def preflight(config_name: str, argv: list[str] | None = None) -> DictConfig | None:
    """Compose ``conf/<config_name>.yaml`` with the command line's overrides before Hydra does, so that an
    unknown option, key or malformed override ends in one line and exit status 2; returns the composed config.
    Runs with Hydra's own flags (-m, --cfg, --help, ...) are left to Hydra (None)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    args = sys.argv[1:] if argv is None else argv
    if any(a.startswith("-") for a in args):
        return None
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(str(CONF), version_base=None):
            return compose(config_name, overrides=list(args))
    except Exception as e:  # hydra raises several types; each becomes one line
        print(f"error: {hydra_error_line(e)}", file=sys.stderr)
        sys.exit(2)
    finally:
        GlobalHydra.instance().clear()


def entry(run: Callable[[DictConfig], Any], config_name: str, timed: bool = True) -> Callable[[], None]:
    """A stage's Hydra app on ``conf/<config_name>.yaml``: ``run`` under :func:`stage_main` (``timed``: its wall time
    recorded in out_dir/timings/)."""
    import hydra

    @hydra.main(version_base=None, config_path=str(CONF), config_name=config_name)
    def main(cfg: DictConfig) -> None:
        stage_main(run, cfg, timed)
    return main


def launch(main: Callable[[], None], config_name: str) -> None:
    """A stage's command line: the one-line checks of :func:`preflight`, then Hydra's ``main``, its job named
    after the stage (the timings, a sweep's folder)."""
    preflight(config_name)
    if not any(a.startswith("hydra.job.name=") for a in sys.argv[1:]):
        sys.argv.append(f"hydra.job.name={config_name}")
    main()


def positional_to_override(key: str) -> None:
    """Let ``python -m pipelines.<stage> VALUE`` mean ``key=VALUE`` (Hydra only takes key=value)."""
    if len(sys.argv) > 1 and "=" not in sys.argv[1] and not sys.argv[1].startswith("-"):
        sys.argv[1] = f"{key}={sys.argv[1]}"


# the keys that tell a matrix stage's runs apart in out_dir/timings/ (a DKN variant by its tag as well)
TIMING_SUFFIX = {"train_den": ("den.hidden_layers",), "train_dkn": ("dkn.d", "dkn.tag"),
                 "monte_carlo": ("mc.shard",), "robustness": ("robustness.shard",), "tune": ("controller.methods",)}


def timing_name(stage: str, cfg: DictConfig) -> str:
    """``stage``, or ``stage@<value>[_<value>]`` for a matrix run (a shard of -1 is the whole study), with
    ``_seed<k>`` for a run on training seed k (``train.seed``): every run of the chain its own record."""
    values = [OmegaConf.select(cfg, k) for k in TIMING_SUFFIX.get(stage, ())]
    values = [v for k, v in zip(TIMING_SUFFIX.get(stage, ()), values)
              if v not in (None, "") and not (k.endswith(".shard") and v == -1)]
    seed = OmegaConf.select(cfg, "train.seed", default=0) or 0
    values = ["_".join(str(x) for x in v) if isinstance(v, ListConfig) else v for v in values]
    name = f"{stage}@{'_'.join(str(v) for v in values)}" if values else stage
    if OmegaConf.select(cfg, "controller.gains", default="paper") == "tuned":
        name += "_tuned"
    return f"{name}_seed{seed}" if seed else name


def write_timing(out_dir: str, name: str, seconds: float) -> None:
    """out_dir/timings/<name>.json: the stage's wall time and the machine it ran on (``ffsr.kernels.machine``). No
    stage reads it as a dependency; the report and the README's stage-time table (tools/stage_times.py) list it."""
    from ffsr.io import atomic_write_text
    from ffsr.kernels import machine

    atomic_write_text(Path(out_dir) / "timings" / f"{name}.json",
                      json.dumps({"stage": name, "wall_time_s": round(seconds, 3),
                                  "finished_unix": round(time.time(), 3), "machine": machine()}) + "\n")


def stage_name(run: Callable) -> str:
    """The stage's name: Hydra's job name (the script, e.g. control_case1) or, composed in-process, the
    module of ``run``."""
    from hydra.core.hydra_config import HydraConfig

    if HydraConfig.initialized():
        return HydraConfig.get().job.name
    return run.__module__.rsplit(".", 1)[-1]


def stage_main(run: Callable[[DictConfig], Any], cfg: DictConfig, timed: bool = True) -> Any:
    """Check the keys every stage takes, call ``run(cfg)``, record its wall time; expected failures
    become one line on stderr and exit status 2."""
    try:
        stage = settings(cfg, StageSettings)
        t0 = time.perf_counter()
        result = run(cfg)
        if timed and OmegaConf.select(cfg, "mode") != "evaluate":   # evaluate mode writes nothing
            write_timing(stage.out_dir, timing_name(stage_name(run), cfg), time.perf_counter() - t0)
        return result
    except (ConfigError, MissingInputError, InputDataError) as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
