"""One schema: each yaml group has exactly its model's keys, every key with a unit says it in conf/,
bad values fail in code as on the command line (the command-line table is tests/test_reliability.py)."""
import re
import subprocess
import sys

import numpy as np
import pytest
import yaml

from ffsr import config, schema
from ffsr.config import ConfigError
from ffsr.control.registry import BUILTIN, ControllerSettings
from tests.stage_utils import CONF, ROOT, group

BUILTIN_NAMES = tuple(s.name for s in BUILTIN)
# every yaml file of a group -> the settings class it must match exactly (plugins: a mapping ffsr/plugins.py checks)
GROUP_FILES = {
    "robot/ffsr6.yaml": config.RobotParams, "plant/default.yaml": config.PlantSettings, "plant/uncertain.yaml": config.PlantSettings,
    "sim/default.yaml": config.DataGenSettings, "dataset/default.yaml": config.DatasetSettings,
    "record/default.yaml": config.RecordSettings, "den/default.yaml": config.DENSettings,
    **{f"dkn/{n}.yaml": config.DKNSettings for n in ("default", "multistep", "input_network", "dmdc_multistep", "identity")},
    "prediction/default.yaml": config.PredictionSettings,
    "readings/default.yaml": config.ReadingSettings, "tune/default.yaml": config.TuneSettings,
    "tables/default.yaml": config.TablesSettings, "mc/default.yaml": config.MCSettings, "case/case1.yaml": config.CaseSettings,
    "case/case2.yaml": config.CaseSettings, "case/case1_paper_scale.yaml": config.CaseSettings,
    "case/case2_paper_scale.yaml": config.CaseSettings, "scale/default.yaml": config.ScaleSettings,
    "robustness/default.yaml": config.RobustnessSettings,
    "capture/default.yaml": config.CaptureSettings, "adaptation/default.yaml": config.AdaptationStudySettings,
    "verify/default.yaml": config.VerifySettings, "train/default.yaml": config.TrainSeedSettings,
    "check/default.yaml": config.CheckSettings, "model_swap/default.yaml": config.ModelSwapSettings,
    **{str(p.relative_to(CONF)): ControllerSettings for p in (CONF / "controller").glob("*.yaml")},
}
FREE_FORM = {"plugins/none.yaml"} | {f"dkn_study/{p.name}" for p in (CONF / "dkn_study").glob("*.yaml")}


def resolved(path: str) -> dict:
    """A group file with its in-group defaults merged in, as Hydra composes it."""
    from omegaconf import OmegaConf

    raw = yaml.safe_load((CONF / path).read_text())
    group_dir = path.split("/")[0]
    merged = OmegaConf.create({})
    for entry in raw.pop("defaults", []):
        if entry != "_self_":
            merged = OmegaConf.merge(merged, resolved(f"{group_dir}/{entry}.yaml"))
    return OmegaConf.to_container(OmegaConf.merge(merged, raw), resolve=False)


def key_tree(cls) -> dict:
    """The yaml key tree a settings class expects: flat sub-groups' keys in their parent's node."""
    out = {}
    for name in cls.model_fields:
        sub = schema.sub_model(cls, name)
        if sub is None:
            out[name] = None
        elif name in schema.flat_fields(cls):
            out |= key_tree(sub)
        else:
            out[name] = key_tree(sub)
    return out


def leaves(cls, prefix: str = ""):
    """(dotted key, unit) of every leaf."""
    for name, f in cls.model_fields.items():
        sub = schema.sub_model(cls, name)
        if sub is not None:
            yield from leaves(sub, prefix if name in schema.flat_fields(cls) else f"{prefix}{name}.")
        else:
            yield prefix + name, (f.json_schema_extra or {}).get("unit", "-")


def yaml_tree(d) -> dict:
    return {k: yaml_tree(v) if isinstance(v, dict) and not all(isinstance(x, int) for x in v) else None
            for k, v in d.items()}


def test_every_group_file_has_a_schema():
    files = {str(p.relative_to(CONF)) for p in CONF.glob("*/*.yaml")}
    assert files == set(GROUP_FILES) | FREE_FORM, files ^ (set(GROUP_FILES) | FREE_FORM)


@pytest.mark.parametrize("path", sorted(p for p in FREE_FORM if p.startswith("dkn_study/")))
def test_every_study_entry_changes_dkn_keys_only_and_names_its_model(path):
    """A DKN study file (`+dkn_study=<name>`, package dkn) overrides keys of the dkn group and gives its model a
    tag of its own, so no study run replaces another model."""
    raw = yaml.safe_load((CONF / path).read_text())
    assert set(raw) <= set(key_tree(config.DKNSettings)) and raw["tag"].startswith("study-"), raw
    tags = [yaml.safe_load(p.read_text())["tag"] for p in (CONF / "dkn_study").glob("*.yaml")]
    assert len(set(tags)) == len(tags)


@pytest.mark.parametrize("path", sorted(GROUP_FILES))
def test_yaml_group_is_shaped_exactly_like_its_dataclass(path):
    raw = resolved(path)
    assert yaml_tree(raw) == key_tree(GROUP_FILES[path])
    if "${" not in str(raw):  # interpolations resolve only in a composed stage config (tested there)
        config.load(GROUP_FILES[path], raw)  # and it validates


@pytest.mark.parametrize("path", sorted(p for p in GROUP_FILES if not p.startswith("controller/")
                                        or p == "controller/paper.yaml"))
def test_every_key_with_a_unit_says_it_in_its_yaml(path):
    """The README's promise: a key whose field has a unit carries ``[unit]`` in its yaml comment (the robot
    file, a transcription of Table 2, states its units once in its header)."""
    text = (CONF / path).read_text()
    header = "\n".join(line for line in text.splitlines() if line.startswith("#"))
    for key, unit in leaves(GROUP_FILES[path]):
        lines = [line for line in text.splitlines() if re.match(rf"\s*{re.escape(key.split('.')[-1])}:", line)]
        if unit == "-" or not lines:   # no unit, or the key comes from another file of the group
            continue
        if path == "robot/ffsr6.yaml":
            assert unit.split(" ")[0] in header, (key, unit)
        else:
            assert any(f"[{unit}]" in line for line in lines), (path, key, unit, lines)


@pytest.mark.parametrize("cls", [c for c in vars(config).values() if isinstance(c, type) and issubclass(c, config.Settings)
                                 and c is not config.Settings] + [ControllerSettings], ids=lambda c: c.__name__)
def test_defaults_live_only_in_conf(cls):
    for name, f in cls.model_fields.items():
        assert f.is_required(), (cls.__name__, name)


def test_importing_the_schema_loads_no_dynamics_and_no_learning():
    """``import ffsr.config`` (the tables and dataset stages, a library user checking settings) loads neither
    pinocchio nor torch."""
    code = "import ffsr.config, sys; print(sorted(m for m in ('pinocchio', 'torch') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True).stdout
    assert out.strip() == "[]", out


def test_settings_are_frozen_and_refuse_unknown_fields(plant):
    with pytest.raises(Exception):
        plant.dt = 0.02
    with pytest.raises(ConfigError, match=r"^sim\.mismatch\.colour: unknown key"):
        config.load(config.PlantSettings, {**plant.to_dict(), "mismatch": {**plant.mismatch.to_dict(), "colour": 1}})


def test_bad_settings_fail_in_code_too(plant):
    """A library user who builds settings in Python meets the command line's checks (its table:
    tests/test_reliability.py), with the nested key named."""
    with pytest.raises(ConfigError, match=r"^sim\.mismatch\.mass_scale: must lie in \(0, inf\)"):
        plant.replace(**{"mismatch.mass_scale": 0.0})
    with pytest.raises(ConfigError, match=r"^dataset\.val_fraction \+ dataset\.test_fraction"):
        config.DatasetSettings(source="", split="trajectory", window=250, val_fraction=0.5, test_fraction=0.5)


def test_arrays_are_read_only(plant):
    with pytest.raises(ValueError):
        plant.theta0[0] = 1.0


def test_round_trip(plant, robot, ctrl):
    assert config.load(config.PlantSettings, plant.to_dict()).to_dict() == plant.to_dict()
    assert config.load(config.RobotParams, robot.to_dict()).to_dict() == robot.to_dict()
    again = config.load(ControllerSettings, ctrl.to_dict())   # flat sub-groups come back from one flat node
    assert again.to_dict() == ctrl.to_dict() and "lam" in ctrl.to_dict() and again.fractional.lam == ctrl.fractional.lam


def test_unknown_and_missing_keys_named(robot, ctrl):
    raw = robot.to_dict()
    raw["base"]["colour"] = "red"
    with pytest.raises(ConfigError, match=r"^robot\.base\.colour: unknown key"):
        config.load(config.RobotParams, raw)
    del raw["base"]["colour"], raw["base"]["mass"]
    with pytest.raises(ConfigError, match=r"^robot\.base\.mass: missing"):
        config.load(config.RobotParams, raw)
    raw = ctrl.to_dict()
    del raw["lam"]
    with pytest.raises(ConfigError, match=r"^controller\.lam: missing"):   # a flat sub-group's key, named at its node
        config.load(ControllerSettings, raw)
    with pytest.raises(ConfigError, match=r"^controller\.gain: unknown key"):
        config.load(ControllerSettings, {**ctrl.to_dict(), "gain": 1.0})


def test_a_flat_key_is_replaced_in_its_sub_group(ctrl):
    """``controller.lam`` is one key of the flat node and one field of the fractional sub-group."""
    changed = ctrl.replace(lam=0.7, qp_solver="daqp")
    assert changed.fractional.lam == 0.7 and changed.mpc.qp_solver == "daqp" and changed.mpc.horizon == ctrl.mpc.horizon
    with pytest.raises(ConfigError, match=r"^controller\.lam: must lie in \(0, 1\)"):
        ctrl.replace(lam=1.5)


@pytest.mark.parametrize("stage", ["control_case1", "control_case2", "benchmark"])
def test_control_stages_compose_and_validate(stage):
    case = group(config.CaseSettings, stage)
    assert np.array_equal(case.theta0, group(config.PlantSettings, stage).theta0)  # ${sim.theta0}
    assert group(ControllerSettings, stage).methods == ("tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc")   # the paper's


def test_one_settings_class_at_two_paths_names_each_path():
    t = group(config.TablesSettings, "tables")
    assert t.paper_table5.key("rmse") == "tables.paper_table5.rmse"
    with pytest.raises(ConfigError, match=r"^tables\.paper_table6\.isci: expected shape \(4,\)"):
        t.replace(**{"paper_table6.isci": [1.0]})


def test_the_settings_reference_is_current():
    """docs/config.md is generated from the schema and conf/ (python tools/config_doc.py): what its ``--check``
    compares, in this process (a fresh one would import every stage again)."""
    from tools import config_doc
    assert config_doc.DOC.read_text() == config_doc.document(), "stale: run python tools/config_doc.py"
