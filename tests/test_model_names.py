"""A model named is the model run: every place a run names a model (``controller.model``, ``controller.jacobian``,
the Monte Carlo ablation's ``mc.ablation.models``) loads the files of the model it names, under every
``train.seed``, and the setup's inputs (the store key, the provenance) list exactly those files."""
from __future__ import annotations

import logging
import shutil

import pytest

from ffsr import artifacts
from ffsr.cases import load_setup
from ffsr.config import ConfigError
from ffsr.control.registry import ControllerSettings
from ffsr.learn import export
from ffsr.plugins import Plugins
from tests.stage_utils import group, inputs_only


@pytest.fixture(scope="module")
def seeded_out(data_out, den_out, dkn_out, tmp_path_factory):
    """The tiny pipeline's DEN l=3 and DKN d=16, and copies of them as training seeds 1 and 2 (only the paths
    matter here: which file is read)."""
    out = inputs_only(data_out, tmp_path_factory.mktemp("names") / "out")
    for seed in (1, 2):
        for name, export_file in (("den_l3", "den.npz"), ("dkn_d16", "dkn.npz")):
            target = artifacts.model_dir(out, artifacts.seeded(name, seed))
            target.mkdir(parents=True)
            shutil.copy(artifacts.model_dir(out, name) / export_file, target / export_file)
    return out


@pytest.fixture
def read_files(monkeypatch):
    """The export files the loaders read, in order."""
    seen = []
    original = export._load

    def recording(cls, path, what):
        seen.append(path)
        return original(cls, path, what)

    monkeypatch.setattr(export, "_load", recording)
    return seen


def _setup(out, robot, model, jacobian, train_seed, extra=()):
    ctrl = group(ControllerSettings, "control_case1").replace(model=model, jacobian=jacobian, methods=("dk_fosmc",))
    return load_setup(out, robot, ctrl, Plugins(), extra_models=extra, train_seed=train_seed)


def _model_file(out, name):
    return artifacts.model_dir(out, name) / ("den.npz" if name.startswith("den") else "dkn.npz")


@pytest.mark.parametrize("model, jacobian, train_seed, loads", [
    ("dkn_d16", "den_l3", 0, ("dkn_d16", "den_l3")),
    ("dkn_d16_seed1", "den_l3", 0, ("dkn_d16_seed1", "den_l3")),
    ("dkn_d16", "den_l3_seed1", 0, ("dkn_d16", "den_l3_seed1")),
    ("dkn_d16_seed1", "den_l3_seed2", 0, ("dkn_d16_seed1", "den_l3_seed2")),
    ("dkn_d16", "den_l3", 2, ("dkn_d16_seed2", "den_l3_seed2")),
    ("dkn_d16_seed2", "den_l3", 2, ("dkn_d16_seed2", "den_l3_seed2")),
    ("dkn_d16", "den_l3_seed1", 1, ("dkn_d16_seed1", "den_l3_seed1")),
])
def test_the_files_loaded_are_the_named_models(seeded_out, robot, read_files, model, jacobian, train_seed, loads):
    setup = _setup(seeded_out, robot, model, jacobian, train_seed)
    expected = {_model_file(seeded_out, name) for name in loads}
    assert set(read_files) == expected and len(read_files) == 2
    assert set(setup.inputs(seeded_out)) == expected


def test_the_ablation_models_load_what_they_name(seeded_out, robot, read_files):
    setup = _setup(seeded_out, robot, "dkn_d16", "den_l3", 0, extra=("dkn_d16_seed2", "dkn_d16_seed1", "linear"))
    names = ("den_l3", "dkn_d16", "dkn_d16_seed2", "dkn_d16_seed1")
    assert read_files == [_model_file(seeded_out, n) for n in names[1:]] + [_model_file(seeded_out, "den_l3")]
    assert set(setup.inputs(seeded_out)) == {*(_model_file(seeded_out, n) for n in names),
                                             artifacts.dataset_dir(seeded_out) / "train.parquet"}
    with pytest.raises(ConfigError, match=r"^mc.ablation.models: dkn_d16_seed2 is training seed 2's model"):
        _setup(seeded_out, robot, "dkn_d16", "den_l3", 1, extra=("dkn_d16_seed2",))


@pytest.mark.parametrize("model, jacobian, key", [("dkn_d16_seed1", "den_l3", "controller.model"),
                                                  ("dkn_d16", "den_l3_seed1", "controller.jacobian")])
def test_a_named_seed_under_another_train_seed_is_refused(seeded_out, robot, model, jacobian, key):
    with pytest.raises(ConfigError, match=rf"^{key}: \w+_seed1 is training seed 1's model, but train.seed=2"):
        _setup(seeded_out, robot, model, jacobian, 2)


def test_a_model_no_training_seed_decides_says_so(seeded_out, robot, read_files, caplog):
    with caplog.at_level(logging.WARNING, logger="ffsr.learn.registry"):
        setup = _setup(seeded_out, robot, "linear", "den_l3", 1)
    assert "controller.model: linear has no training seed; train.seed=1 runs it as named" in caplog.text
    assert set(read_files) == {_model_file(seeded_out, "den_l3_seed1")}
    assert set(setup.inputs(seeded_out)) == {_model_file(seeded_out, "den_l3_seed1"),
                                              artifacts.dataset_dir(seeded_out) / "train.parquet"}
