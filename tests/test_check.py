"""`python -m pipelines.check` on a small committed DVC project (the tiny simulate and dataset stages, its
dvc.lock in git, its reference written by `verify.refresh=true`): rerun into a scratch folder, both stages are
identical; against a committed run whose dataset numbers were others, the dataset differs and says where; a stage
dvc.yaml does not have is one line, exit 2."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.conftest import TINY_DATA
from tests.stage_utils import TINY_SIM, run_cli

SIM = " ".join([*TINY_SIM, *TINY_DATA])


@pytest.fixture(scope="module")
def committed(tmp_path_factory):
    root = tmp_path_factory.mktemp("check") / "project"
    root.mkdir()
    (root / "dvc.yaml").write_text(f"""stages:
  simulate:
    cmd: python -m pipelines.simulate out_dir=outputs seed=0 {SIM}
    outs: [outputs/sim, outputs/robot, outputs/recordings/simulate]
  dataset:
    cmd: python -m pipelines.dataset out_dir=outputs seed=0
    deps: [outputs/sim/trajectories.parquet]
    outs: [outputs/dataset]
""")
    dvc = [sys.executable, "-m", "dvc"]
    env = os.environ | {"PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}   # its python
    for cmd in (["git", "init", "-q"], [*dvc, "init", "-q"], [*dvc, "config", "core.analytics", "false"],
                [*dvc, "repro", "-q"], ["git", "add", "-A"],
                ["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "run"]):
        res = subprocess.run(cmd, cwd=root, capture_output=True, text=True, env=env)
        assert res.returncode == 0, (cmd, res.stdout, res.stderr)
    res = run_cli("pipelines.verify", f"verify.root={root}", "verify.refresh=true")
    assert res.returncode == 0, res.stderr
    return root


def check(root, scratch, *args):
    res = run_cli("pipelines.check", f"verify.root={root}", f"check.scratch={scratch}",
                  "check.stages=[simulate,dataset]", *args)
    return res.returncode, res.stdout, res.stderr


@pytest.mark.slow
def test_a_rerun_of_the_committed_slice_is_identical(committed, tmp_path):
    code, out, err = check(committed, tmp_path / "scratch")
    lines = out.strip().splitlines()
    assert code == 0, (out, err)
    assert lines[0].split()[:2] == ["simulate", "identical"] and lines[1].split()[:2] == ["dataset", "identical"]
    assert lines[-1].startswith("2 stages in ") and "kernels" in lines[-1]
    assert (tmp_path / "scratch" / "outputs" / "dataset" / "train.parquet").is_file()
    assert not (committed / "outputs" / "timings" / "check.json").exists()


@pytest.mark.slow
def test_a_committed_run_with_other_numbers_differs_and_says_where(committed, tmp_path):
    import shutil
    project = tmp_path / "p"
    shutil.copytree(committed, project, symlinks=True)
    ref = project / "reference" / "dataset.json"
    numbers = json.loads(ref.read_text())
    f, nums = next((f, n) for f, n in numbers.items() if n)
    key = next(iter(nums))
    nums[key] = nums[key] * 1.01 + 1.0
    ref.write_text(json.dumps(numbers))
    lock = project / "dvc.lock"
    parsed = yaml.safe_load(lock.read_text())
    parsed["stages"]["dataset"]["outs"][0]["md5"] = "0" * 32 + ".dir"     # other bytes committed
    lock.write_text(yaml.safe_dump(parsed, sort_keys=False))
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qam", "other"], cwd=project,
                   check=True)
    code, out, err = check(project, tmp_path / "scratch")
    got = {l.split()[0]: l for l in out.strip().splitlines()}
    assert code == 1 and got["simulate"].split()[1] == "identical", (out, err)
    assert got["dataset"].split()[1] == "differs" and f"{f}:{key}" in got["dataset"], out


@pytest.mark.slow
def test_a_stage_dvc_yaml_lacks_is_one_line(committed, tmp_path):
    code, out, err = check(committed, tmp_path / "scratch", "check.stages=[simulate,no_such]")
    errors = [l for l in err.splitlines() if l.startswith("error")]
    assert code == 2 and len(errors) == 1 and "no_such" in errors[0] and "Traceback" not in err, err


def _worker_keys(node, path=""):
    from omegaconf import DictConfig

    for k, v in node.items():
        key = f"{path}{k}"
        if isinstance(v, DictConfig):
            yield from _worker_keys(v, f"{key}.")
        elif k == "workers":
            yield key


def test_behind_an_emulator_every_stage_with_workers_runs_in_one_process():
    """qemu-user emulates one process, so a stage's spawned workers would run natively: behind a prefix, each stage
    of dvc.yaml whose config has a worker count gets it set to 1 (and its command is dvc.yaml's otherwise); without a
    prefix the command is dvc.yaml's as it is."""
    from pipelines.check import ONE_PROCESS, behind
    from tests.stage_utils import ROOT, compose_config

    names = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    for base in names:
        if base.endswith("_seeds") or base in ("tables",) or not (ROOT / "conf" / f"{base}.yaml").is_file():
            continue
        keys = set(_worker_keys(compose_config(base, ["out_dir=/tmp/x"])))
        if base in ONE_PROCESS:                   # a key the stage has (Hydra refuses another)
            assert ONE_PROCESS[base].split("=")[0] in keys, (base, keys)
        assert f"{base}.workers" not in keys or base in ONE_PROCESS, base   # a stage's own worker count is covered
    cmd = "python -m pipelines.simulate out_dir=/s seed=0"
    assert behind("", "simulate", cmd) == f"{sys.executable} -m pipelines.simulate out_dir=/s seed=0"
    assert behind("qemu-x86_64 -cpu Haswell", "monte_carlo_seeds@2", "python -m pipelines.monte_carlo") == (
        f"qemu-x86_64 -cpu Haswell {sys.executable} -m pipelines.monte_carlo mc.workers=1")
    assert behind("qemu-x86_64 -cpu Haswell", "train_den@1", "python -m pipelines.train_den") == (
        f"qemu-x86_64 -cpu Haswell {sys.executable} -m pipelines.train_den")
