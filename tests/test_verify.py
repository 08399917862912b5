"""`python -m pipelines.verify` on a small DVC project of the tiny pipeline's outputs (its dvc.lock committed by
`dvc commit`, its reference written by `verify.refresh=true`): identical as committed; one number moved by 1e-6
relative: that stage differs; the simulate stage rerun on other kernels (last-bit noise): equal within tolerance;
a trained model whose metrics moved inside the committed training seeds' spread: within training noise, and outside
it: differs; bad input: one line, exit 2."""
import json
import shutil
import subprocess

import pandas as pd
import pytest

from tests.conftest import TINY_DATA
from tests.stage_utils import TINY_SIM, run_cli

DVC_YAML = """stages:
  simulate:
    cmd: "true"
    outs: [outputs/sim, outputs/recordings/simulate]
  dataset:
    cmd: "true"
    outs: [outputs/dataset]
  train_den:
    matrix:
      l: [3]
    cmd: "true"
    outs: ["outputs/models/den_l${item.l}/den.npz"]
    metrics: ["outputs/models/den_l${item.l}/metrics.json"]
  train_den_seeds:
    matrix:
      seed: [1, 2]
      l: [3]
    cmd: "true"
    outs: ["outputs/models/den_l${item.l}_seed${item.seed}/den.npz"]
    metrics: ["outputs/models/den_l${item.l}_seed${item.seed}/metrics.json"]
"""


def verify(root, *args):
    res = run_cli("pipelines.verify", f"verify.root={root}", *args)
    return res.returncode, res.stdout + res.stderr


@pytest.fixture(scope="module")
def committed(tmp_path_factory, data_out, den_out):
    from pipelines import train_den
    from tests.conftest import TINY_DEN
    from tests.stage_utils import compose_stage, inputs_only

    seeds = inputs_only(data_out, tmp_path_factory.mktemp("verify_seeds") / "out", ("dataset",))
    for k in (1, 2):
        train_den.run(compose_stage("train_den", seeds, [*TINY_DEN, f"train.seed={k}"]))
    root = tmp_path_factory.mktemp("verify") / "project"
    for part in ("sim", "dataset", "models/den_l3", "recordings/simulate"):
        if (data_out / part).exists():
            shutil.copytree(data_out / part, root / "outputs" / part)
    for k in (1, 2):
        shutil.copytree(seeds / "models" / f"den_l3_seed{k}", root / "outputs" / "models" / f"den_l3_seed{k}")
    (root / "outputs" / "recordings" / "simulate").mkdir(parents=True, exist_ok=True)
    (root / "outputs" / "recordings" / "simulate" / "traj000.rrd").write_bytes(b"a recording")
    (root / "dvc.yaml").write_text(DVC_YAML)
    for cmd in (["dvc", "init", "--no-scm", "-q"], ["dvc", "config", "core.analytics", "false"],
                ["dvc", "commit", "-f", "-q"]):
        subprocess.run(cmd, cwd=root, check=True, capture_output=True)
    code, out = verify(root, "verify.refresh=true")
    assert code == 0 and (root / "reference" / "train_den@3.json").is_file(), out
    return root


@pytest.fixture
def project(committed, tmp_path):
    shutil.copytree(committed, tmp_path / "p", symlinks=True)
    return tmp_path / "p"


def lines(out: str) -> dict[str, str]:
    return {l.split()[0]: l.split(None, 1)[1] for l in out.strip().splitlines() if l and not l.startswith("error")}


def test_a_run_that_never_settles_on_both_sides_is_equal():
    """A settling time of inf in the reference and in the rerun is the same number, not a relative difference of nan;
    inf against a finite value still differs."""
    from ffsr.verify import compare

    ref = {"outputs/control/case1/metrics.csv": {"dk_fosmc/settling_time": float("inf"), "dk_mpc/rmse": 0.02}}
    assert compare(ref, {k: dict(v) for k, v in ref.items()}) == (True, "the numbers are equal")
    moved = {"outputs/control/case1/metrics.csv": {"dk_fosmc/settling_time": 12.0, "dk_mpc/rmse": 0.02}}
    ok, detail = compare(ref, moved)
    assert not ok and "settling_time" in detail


def test_a_metric_no_training_seed_moves_is_inside_its_band_when_equal_within_tolerance():
    """A controller that uses no learned model has the same metric on every seed: its band has zero width, and a
    rerun equal to it within verify's tolerance is inside it; one a millionth off is not."""
    from ffsr.verify import within_training_noise

    def stage(explicit, learned, root=""):
        return {f"outputs/{root}control/case1/metrics.json": {"exp_ctfosmc.rmse": explicit, "tfo_mpc.rmse": learned}}

    family = [stage(0.0268027, 0.020), stage(0.0268027, 0.021, "seeds/seed1/"), stage(0.0268027, 0.019, "seeds/seed2/")]
    ok, detail = within_training_noise(family, stage(0.0268027 * (1 + 1e-12), 0.0205))
    assert ok, detail
    ok, detail = within_training_noise(family, stage(0.0268027 * (1 + 1e-6), 0.0205))
    assert not ok and "exp_ctfosmc.rmse" in detail and "outside the training-noise band" in detail


@pytest.mark.slow
def test_the_committed_run_is_identical_and_a_new_recording_changes_nothing(project):
    (project / "outputs" / "recordings" / "simulate" / "traj000.rrd").write_bytes(b"another recording")
    code, out = verify(project)
    assert code == 0 and lines(out) == {"simulate": "identical", "dataset": "identical", "train_den@3": "identical",
                                        "train_den_seeds@1-3": "identical", "train_den_seeds@2-3": "identical"}, out


@pytest.mark.slow
def test_one_number_moved_by_a_millionth_is_named(project):
    """A stage no training seed decides (simulate): a number moved by 1e-6 relative differs, named."""
    path = project / "outputs" / "sim" / "summary.json"
    m = json.loads(path.read_text())
    key = max((k for k, v in m.items() if type(v) in (int, float)), key=lambda k: abs(m[k]))   # above the floor ATOL
    m[key] *= 1 + 1e-6
    path.write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")
    code, out = verify(project)
    got = lines(out)
    assert code == 1 and got["dataset"] == "identical" and got["simulate"].startswith("differs"), out
    assert f"summary.json:{key}" in got["simulate"] and "relative 1.0e-06" in got["simulate"]


@pytest.mark.slow
def test_last_bit_noise_of_other_kernels_is_equal_within_tolerance(project):
    """The simulate stage rerun on OpenBLAS's SSE3 kernels, unpinned: other bytes, the same numbers to 1e-9."""
    res = run_cli("pipelines.simulate", f"out_dir={project / 'outputs'}", *TINY_SIM, *TINY_DATA,
                  env={"FFSR_KERNELS": "native", "OPENBLAS_CORETYPE": "Prescott"})
    assert res.returncode == 0, res.stderr
    code, out = verify(project)
    got = lines(out)
    assert code == 0 and got["simulate"].startswith("equal within tolerance (largest relative difference"), out
    assert got["dataset"] == "identical"


def _seed_metrics(project) -> list[dict]:
    models = project / "outputs" / "models"
    return [json.loads((models / n / "metrics.json").read_text()) for n in ("den_l3", "den_l3_seed1", "den_l3_seed2")]


@pytest.mark.slow
def test_a_model_that_moved_inside_the_seeds_spread_is_within_training_noise(project):
    """Seed 0's metrics replaced by the mean over the three committed seeds (inside every prediction interval by
    construction): not equal to 1e-9, within training noise, exit 0; the rule is in the line."""
    per_seed = _seed_metrics(project)
    path = project / "outputs" / "models" / "den_l3" / "metrics.json"
    m = per_seed[0]
    for k, v in m.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            m[k] = sum(p[k] for p in per_seed) / 3
    path.write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")
    code, out = verify(project)
    got = lines(out)
    assert code == 0 and got["train_den@3"].startswith("within training noise (all "), out
    assert "prediction interval of the 3 committed training seeds" in got["train_den@3"]
    assert got["train_den_seeds@1-3"] == "identical" and got["simulate"] == "identical"


@pytest.mark.slow
def test_a_model_outside_the_seeds_spread_differs_and_says_where(project):
    """Seed 1's one-step RMSE ten times the committed seeds' largest: differs, naming the metric and the band."""
    per_seed = _seed_metrics(project)
    path = project / "outputs" / "models" / "den_l3_seed1" / "metrics.json"
    m = per_seed[1]
    m["test_rmse_one_step"] = 10 * max(p["test_rmse_one_step"] for p in per_seed)
    path.write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")
    code, out = verify(project)
    got = lines(out)
    assert code == 1 and got["train_den_seeds@1-3"].startswith("differs"), out
    assert "metrics.json:test_rmse_one_step" in got["train_den_seeds@1-3"]
    assert "outside the training-noise band" in got["train_den_seeds@1-3"] and got["train_den@3"] == "identical"


@pytest.mark.slow
def test_other_bytes_without_a_reference_are_not_verified(project):
    """A stage whose bytes moved and whose reference is not committed is named, the others still listed; exit 1."""
    (project / "reference" / "dataset.json").unlink()
    train = project / "outputs" / "dataset" / "train.parquet"
    pd.read_parquet(train).iloc[:-1].to_parquet(train)
    code, out = verify(project)
    got = lines(out)
    assert code == 1 and got["simulate"] == "identical" and got["train_den@3"] == "identical", out
    assert got["dataset"].startswith("not verified (other bytes than dvc.lock's, and no reference/dataset.json"), out


@pytest.mark.slow
def test_a_rerun_that_rewrote_dvc_lock_is_checked_against_the_committed_lock(project):
    """`dvc repro` rewrites the workspace's dvc.lock with what it made; git's HEAD:dvc.lock is the committed run."""
    for cmd in (["git", "init", "-q"], ["git", "add", "dvc.lock", "dvc.yaml"],
                ["git", "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "run"]):
        subprocess.run(cmd, cwd=project, check=True, capture_output=True)
    path = project / "outputs" / "sim" / "summary.json"
    m = json.loads(path.read_text())
    key = max((k for k, v in m.items() if type(v) in (int, float)), key=lambda k: abs(m[k]))   # above the floor ATOL
    m[key] *= 1 + 1e-6
    path.write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")
    subprocess.run(["dvc", "commit", "-f", "-q"], cwd=project, check=True, capture_output=True)
    code, out = verify(project)
    got = lines(out)
    assert code == 1 and got["simulate"].startswith("differs") and got["dataset"] == "identical", out


@pytest.mark.slow
@pytest.mark.parametrize("damage, start", [
    ("no_outputs", "error: missing input"),
    ("corrupt_parquet", "error: "),
])
def test_bad_input_is_one_line(project, damage, start):
    if damage == "no_outputs":
        shutil.rmtree(project / "outputs")
        start = f"error: no outputs of dvc.lock in {project.resolve()}"
    else:
        (project / "outputs" / "dataset" / "test.parquet").write_text("not parquet")
        start = f"error: {project.resolve() / 'outputs' / 'dataset' / 'test.parquet'}: not readable"
    code, out = verify(project)
    err = [l for l in out.splitlines() if l.startswith("error")]
    assert code == 2 and len(err) == 1 and err[0].startswith(start) and "Traceback" not in out, out
