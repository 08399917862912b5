"""One schema: each yaml group has exactly its dataclass's keys, every field carries a unit and a range,
bad values name their key and the allowed range, in code as on the command line."""
import dataclasses
import typing
from pathlib import Path

import numpy as np
import pytest
import yaml

from ffsr import config as C
from ffsr.config import ConfigError
from tests.stage_utils import CONF, compose_config, group, run_cli

# every yaml file of a group -> the settings class it must match exactly
GROUP_FILES = {
    "robot/ffsr6.yaml": C.RobotParams, "plant/default.yaml": C.PlantSettings, "plant/uncertain.yaml": C.PlantSettings,
    "sim/default.yaml": C.DataGenSettings, "dataset/default.yaml": C.DatasetSettings,
    "record/default.yaml": C.RecordSettings, "den/default.yaml": C.DENSettings, "dkn/default.yaml": C.DKNSettings,
    "tables/default.yaml": C.TablesSettings, "mc/default.yaml": C.MCSettings, "case/case1.yaml": C.CaseSettings, "case/case2.yaml": C.CaseSettings,
    **{f"controller/{n}.yaml": C.ControllerSettings for n in ("paper", "all", *C.CONTROLLERS)},
}


def resolved(path: str) -> dict:
    """A group file with its in-group defaults merged in, as Hydra composes it."""
    from omegaconf import OmegaConf

    raw = yaml.safe_load((CONF / path).read_text())
    group = path.split("/")[0]
    merged = OmegaConf.create({})
    for entry in raw.pop("defaults", []):
        if entry != "_self_":
            merged = OmegaConf.merge(merged, resolved(f"{group}/{entry}.yaml"))
    return OmegaConf.to_container(OmegaConf.merge(merged, raw), resolve=False)


def settings_classes():
    return [c for c in vars(C).values() if isinstance(c, type) and issubclass(c, C.Settings) and c is not C.Settings]


def key_tree(cls) -> dict:
    hints = typing.get_type_hints(cls)
    return {f.name: key_tree(hints[f.name]) if isinstance(hints[f.name], type) and issubclass(hints[f.name], C.Settings)
            else None for f in dataclasses.fields(cls)}


def yaml_tree(d) -> dict:
    return {k: yaml_tree(v) if isinstance(v, dict) and not all(isinstance(x, int) for x in v) else None
            for k, v in d.items()}


def test_every_group_file_has_a_schema():
    files = {str(p.relative_to(CONF)) for p in CONF.glob("*/*.yaml")}
    assert files == set(GROUP_FILES), files ^ set(GROUP_FILES)


@pytest.mark.parametrize("path", sorted(GROUP_FILES))
def test_yaml_group_is_shaped_exactly_like_its_dataclass(path):
    raw = resolved(path)
    assert yaml_tree(raw) == key_tree(GROUP_FILES[path])
    if "${" not in str(raw):  # interpolations resolve only in a composed stage config (tested there)
        C.load(GROUP_FILES[path], raw)  # and it validates


@pytest.mark.parametrize("cls", settings_classes(), ids=lambda c: c.__name__)
def test_fields_carry_units_and_no_defaults(cls):
    for f in dataclasses.fields(cls):
        assert "unit" in f.metadata, (cls.__name__, f.name)
        assert f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING, (cls.__name__, f.name)


def test_defaults_live_only_in_conf():
    with pytest.raises(TypeError):
        C.DatasetSettings()


def test_bad_settings_fail_in_code_too(plant):
    with pytest.raises(ConfigError, match=r"^sim\.dt: must lie in \(0, inf\) \[s\], got -1"):
        plant.replace(dt=-1)
    with pytest.raises(ConfigError, match=r"^sim\.mismatch\.mass_scale: must lie in \(0, inf\)"):
        plant.replace(**{"mismatch.mass_scale": 0.0})
    with pytest.raises(ConfigError, match=r"^dataset\.val_fraction \+ dataset\.test_fraction"):
        C.DatasetSettings(source="", split="trajectory", window=250, val_fraction=0.5, test_fraction=0.5)
    with pytest.raises(ConfigError, match=r"^sim\.theta0: expected shape \(6,\)"):
        plant.replace(theta0=[0.0, 1.0])


def test_arrays_are_read_only(plant):
    with pytest.raises(ValueError):
        plant.theta0[0] = 1.0


def test_round_trip(plant, robot):
    assert C.load(C.PlantSettings, plant.to_dict()).to_dict() == plant.to_dict()
    again = C.load(C.RobotParams, robot.to_dict())
    assert again.total_mass == robot.total_mass and np.array_equal(again.links.com, robot.links.com)


def test_unknown_and_missing_keys_named(robot):
    raw = robot.to_dict()
    raw["base"]["colour"] = "red"
    with pytest.raises(ConfigError, match=r"^robot\.base\.colour: unknown key"):
        C.load(C.RobotParams, raw)
    del raw["base"]["colour"], raw["base"]["mass"]
    with pytest.raises(ConfigError, match=r"^robot\.base\.mass: missing"):
        C.load(C.RobotParams, raw)


@pytest.mark.parametrize("override, key", [
    ("sim.dt=0", "sim.dt"), ("sim.dt=-0.01", "sim.dt"), ("sim.substeps=0", "sim.substeps"),
    ("sim.num_trajectories=0", "sim.num_trajectories"), ("sim.steps=1", "sim.steps"),
    ("sim.torque_limit=nan", "sim.torque_limit"), ("sim.substeps=2.5", "sim.substeps"),
    ("sim.mismatch.mass_scale=-1", "sim.mismatch.mass_scale"), ("seed=abc", "seed"), ("seed=-1", "seed"),
    ("sim.disturbance.enabled=3", "sim.disturbance.enabled"), ("record.trajectories=[0,-1]", r"record.trajectories\[1\]"),
    ("sim.excitation.theta_range=[1,1,1]", "sim.excitation.theta_range"),
])
def test_bad_override_is_named_with_its_range(override, key):
    cfg = compose_config("simulate", [override])
    from pipelines import simulate
    with pytest.raises(ConfigError, match="^" + key.replace(".", r"\.")):
        simulate.run(cfg)


@pytest.mark.parametrize("stage", ["control_case1", "control_case2", "benchmark"])
def test_control_stages_compose_and_validate(stage):
    case = group(C.CaseSettings, stage)
    assert np.array_equal(case.theta0, group(C.PlantSettings, stage).theta0)  # ${sim.theta0}
    assert group(C.ControllerSettings, stage).methods == C.CONTROLLERS


@pytest.mark.parametrize("override, key", [
    ("controller.alpha=0", "controller.alpha"), ("controller.lam=1", "controller.lam"),
    ("controller.lam=0", "controller.lam"), ("controller.horizon=0", "controller.horizon"),
    ("controller.Qz=[1,1,1,1,1,1,1,1,1,1,1,-1]", "controller.Qz"), ("controller.R=[1,1,1,1,1,0]", "controller.R"),
    ("controller.qp_solver=cvxopt", "controller.qp_solver"), ("controller.gl_memory=0", "controller.gl_memory"),
    ("controller.methods=[tfo_mpc,pid]", r"controller.methods\[1\]"), ("case.duration=-1", "case.duration"),
    ("case.target=[1,2]", "case.target"), ("controller.xi=[1]", "controller.xi"),
])
def test_bad_controller_and_case_values_are_named(override, key):
    cls = C.CaseSettings if override.startswith("case") else C.ControllerSettings
    with pytest.raises(ConfigError, match="^" + key.replace(".", r"\.")):
        group(cls, "control_case1", [override])


def test_one_settings_class_at_two_paths_names_each_path():
    t = group(C.TablesSettings, "tables")
    assert t.paper_table5.key("rmse") == "tables.paper_table5.rmse"
    with pytest.raises(ConfigError, match=r"^tables\.paper_table6\.isci: expected shape \(4,\)"):
        t.replace(**{"paper_table6.isci": [1.0]})


def test_robot_overrides_reach_the_den_stage():
    """train_den composes the robot group (its analytic floor), so robot.* overrides reach it."""
    assert group(C.RobotParams, "train_den", ["robot.base.mass=50"]).base.mass == 50.0


def test_velocity_loop_refuses_an_unstable_time_constant(robot, plant, datagen):
    from ffsr.control.velocity_loop import VelocityLoop
    with pytest.raises(ConfigError, match=r"^sim\.velocity_loop\.time_constant: must be >= 2 sim\.dt"):
        VelocityLoop(robot, datagen.velocity_loop.replace(time_constant=0.015), plant.dt)


@pytest.mark.slow
def test_cli_non_integer_seed_is_one_line():
    res = run_cli("pipelines.simulate", "seed=abc", "out_dir=/nonexistent/never")
    assert res.returncode == 2 and res.stderr.strip() == "error: seed: expected an integer in [0, inf), got 'abc'"


def test_describe_lists_every_leaf_with_unit():
    rows = C.describe(C.PlantSettings)
    keys = [r[0] for r in rows]
    assert "sim.mismatch.mass_scale" in keys and "sim.dt" in keys
    assert dict((r[0], r[1]) for r in rows)["sim.dt"] == "s"
