"""dvc.yaml stays consistent with the code and the configs (no dvc run needed).

Each stage's code dependencies are derived from what its module imports, transitively inside ffsr/ and
pipelines/, and its config dependencies from the defaults lists its primary config composes
(tools/dvc_deps.py, which writes them into dvc.yaml). dvc.yaml must list every one of them (a folder covers
what is under it) and nothing that is not one of them.
"""
import itertools
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

from ffsr import artifacts
from ffsr.config import MCSettings
from ffsr.control.registry import ControllerSettings
from ffsr.learn import registry as models
from tests.stage_utils import compose_config, group
from tools import dvc_deps

ROOT = Path(__file__).resolve().parent.parent
OUT = "${out_dir}"
RAW_STAGES = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def _path(entry) -> str:
    """An outs or metrics entry's path (``path`` or ``{path: {cache: false}}``)."""
    return entry if isinstance(entry, str) else next(iter(entry))


def _uncached(entry) -> bool:
    return not isinstance(entry, str) and next(iter(entry.values())).get("cache") is False


# every stage with its outs and metrics as paths; what git keeps (cache: false) in UNCACHED
STAGES = {n: {**st, **{k: [_path(o) for o in st[k]] for k in ("outs", "metrics") if k in st}}
          for n, st in RAW_STAGES.items()}
UNCACHED = {_path(o) for st in RAW_STAGES.values() for k in ("outs", "metrics") for o in st.get(k, []) if _uncached(o)}
DATA_FILES = {"docs/split_study.csv", "docs/choices.md"}   # tracked data a stage reads
PARAMS = yaml.safe_load((ROOT / "params.yaml").read_text())


def stage_dependencies(cmd: str) -> set[str]:
    return dvc_deps.stage_files(cmd)


def covers(dep: str, f: str) -> bool:
    return f == dep or f.startswith(dep.rstrip("/") + "/")


def _fill(text: str, item: dict) -> str:
    for k, v in item.items():
        text = text.replace("${item.%s}" % k, str(v))
    return text


def _outs(st: dict, item: dict) -> list[str]:
    return [_fill(o, item) for o in st.get("outs", []) + st.get("metrics", [])]


def param(value):
    """A matrix's values: a list, or ``${a.b}`` naming one in params.yaml."""
    if isinstance(value, str) and value.startswith("${"):
        node = PARAMS
        for part in value[2:-1].split("."):
            node = node[part]
        return node
    return value


def matrix_items(st: dict) -> list[dict]:
    """Every entry of a stage's matrix (DVC's: the product of its keys' values)."""
    if "matrix" not in st:
        return [{}]
    keys = list(st["matrix"])
    return [dict(zip(keys, combo)) for combo in itertools.product(*(param(st["matrix"][k]) for k in keys))]


def test_every_data_dependency_is_an_earlier_stages_output():
    """The stages are listed in an order DVC can run them top to bottom: an ${out_dir} input of a stage is
    written by a stage above it (a matrix stage by one of its entries)."""
    written: list[str] = []
    for name, st in STAGES.items():
        items = matrix_items(st)
        for item in items:
            for dep in (_fill(d, item) for d in st["deps"] if d.startswith(OUT)):
                assert any(covers(o, dep) or covers(dep, o) for o in written), (name, dep)
        for item in items:
            written += _outs(st, item)


def test_the_seed_stages_count_the_seeds_the_tables_count():
    """dvc.yaml's seed matrices read params.yaml's train node, the tables stage conf/train/default.yaml: equal."""
    conf = yaml.safe_load((ROOT / "conf" / "train" / "default.yaml").read_text())
    assert {k: conf[k] for k in PARAMS["train"]} == PARAMS["train"] and conf["seed"] == 0
    entries = matrix_items(STAGES["monte_carlo_seeds"])
    assert [e["seed"] for e in entries] == conf["seeds"]
    ctrl = group(ControllerSettings, "control_case1")
    for stage in ("control_case1_seeds", "monte_carlo_seeds", "robustness_seeds", "capture_seeds"):
        deps = STAGES[stage]["deps"]
        for name, kind in ((ctrl.jacobian, "jacobian"), (ctrl.model, "lifted")):
            for f in models.resolve(name, kind).for_seed(7).inputs(OUT):
                assert _fill(str(f), {}).replace("seed7", "seed${item.seed}") in deps, (stage, f)
        assert any(o.startswith(str(artifacts.seed_root(OUT, 7)).replace("seed7", "seed${item.seed}"))
                   for o in STAGES[stage]["outs"])


@pytest.mark.parametrize("name", list(STAGES))
def test_code_and_config_dependencies_are_complete_and_current(name):
    st = STAGES[name]
    listed = [d for d in st["deps"] if not d.startswith(OUT) and d not in DATA_FILES]
    needed = stage_dependencies(st["cmd"])
    missing = sorted(f for f in needed if not any(covers(d, f) for d in listed))
    stale = sorted(d for d in listed if not any(covers(d, f) for f in needed))
    assert not missing, f"{name}: dvc.yaml misses {missing}"
    assert not stale, f"{name}: dvc.yaml lists {stale}, which the stage does not use"


def test_the_deps_are_generated_and_current():
    """Nobody lists code deps by hand: tools/dvc_deps.py writes them, and dvc.yaml is what it writes."""
    res = subprocess.run([sys.executable, "tools/dvc_deps.py", "--check"], capture_output=True, text=True, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert "ffsr/control" in STAGES["monte_carlo"]["deps"]   # every controller module, a new one included


def test_the_derivation_sees_lazy_and_package_imports():
    files = stage_dependencies("python -m pipelines.benchmark")
    assert "ffsr/learn/den.py" in files  # imported inside a function
    assert "ffsr/learn/__init__.py" not in files   # a docstring-only package file
    assert "conf/plant/default.yaml" in stage_dependencies("python -m pipelines.simulate")
    case1 = stage_dependencies("python -m pipelines.control_case1")
    assert {"conf/controller/paper.yaml", "conf/plant/default.yaml", "ffsr/control/tfo_mpc.py"} <= case1


def test_matrix_matches_tables_config_and_artifact_paths():
    tables = yaml.safe_load((ROOT / "conf" / "tables" / "default.yaml").read_text())
    assert PARAMS["ablation"]["den_layers"] == tables["den_layers"]
    assert PARAMS["ablation"]["dkn_dims"] == tables["dkn_dims"]
    deps = set(STAGES["tables"]["deps"])
    assert {str(artifacts.den_dir(OUT, l) / "metrics.json") for l in tables["den_layers"]} <= deps
    assert {str(artifacts.dkn_dir(OUT, d) / "metrics.json") for d in tables["dkn_dims"]} <= deps
    assert str(artifacts.dataset_dir(OUT)) not in deps and str(artifacts.prediction_dir(OUT) / "dmdc.json") in deps   # no fit in the report
    assert STAGES["tables"]["metrics"] == [str(artifacts.metrics_dir(OUT))]   # the only metrics (ffsr/report/metrics.py)
    assert str(artifacts.claims_path(OUT)) in STAGES["tables"]["outs"]
    assert {str(artifacts.control_dir(OUT, c) / f) for c in tables["cases"] for f in ("metrics.csv", "provenance.json")} <= deps
    for c in (1, 2):
        st = STAGES[f"control_case{c}"]
        ctrl = group(ControllerSettings, f"control_case{c}")  # the models the stage reads by default
        wanted = {str(f) for name, kind in ((ctrl.jacobian, "jacobian"), (ctrl.model, "lifted"))
                  for f in models.resolve(name, kind).inputs(OUT)}
        assert wanted <= set(st["deps"]) | {d + "/train.parquet" for d in st["deps"]}
        assert str(artifacts.recordings_dir(OUT, "control", f"case{c}")) in st["outs"]
        assert str(artifacts.control_dir(OUT, c) / "metrics.json") in st["outs"] and "metrics" not in st
    mc_deps = set(STAGES["monte_carlo"]["deps"])
    mc = group(MCSettings, "monte_carlo")
    ctrl = group(ControllerSettings, "monte_carlo")
    for name, kind in ((ctrl.jacobian, "jacobian"), (ctrl.model, "lifted"), *((m, "lifted") for m in mc.ablation.models)):
        for f in models.resolve(name, kind).inputs(OUT):
            assert any(covers(d, str(f)) for d in mc_deps), (name, f)
    outs = {o for st in STAGES.values() for o in st["outs"]}
    assert {str(artifacts.sim_dir(OUT)), str(artifacts.dataset_dir(OUT)), str(artifacts.tables_dir(OUT)), str(artifacts.report_path(OUT)),
            str(artifacts.den_dir(OUT, "${item.l}") / "den.npz"), str(artifacts.dkn_dir(OUT, "${item.d}") / "dkn.npz")} <= outs
    assert str(artifacts.monte_carlo_dir(OUT) / "summary.csv") in deps


def written_files(d) -> set[str]:
    return {p.relative_to(d).as_posix().split("/")[0] for p in d.rglob("*") if p.is_file()}


def test_file_outputs_list_everything_the_stage_writes(mc_out):
    """Stages whose folder holds a metrics file list their files one by one (DVC refuses an output inside
    another); a file left off would be untracked."""
    out, _ = mc_out
    st = STAGES["monte_carlo"]
    declared = set()
    for p in st["outs"] + st.get("metrics", []):
        if p.startswith(str(artifacts.monte_carlo_dir(OUT)) + "/"):
            declared.add(Path(p).name)
    assert declared == written_files(artifacts.monte_carlo_dir(out))
    for name, folder, item in (("train_den", artifacts.den_dir(out, 3), "${item.l}"), ("train_dkn", artifacts.dkn_dir(out, 16), "${item.d}")):
        st = STAGES[name]
        declared = {p.rsplit("/", 1)[1] for p in st["outs"] + st.get("metrics", []) if "/models/" in p}
        assert declared == written_files(folder), name


@pytest.mark.parametrize("stage", ["robustness", "capture", "adaptation"])
def test_map_capture_and_adaptation_outputs_list_every_file(request, stage):
    out = request.getfixturevalue({"robustness": "map_out", "capture": "capture_out", "adaptation": "adaptation_out"}[stage])[0]
    st = STAGES[stage]
    folder = {"robustness": artifacts.robustness_dir, "capture": artifacts.capture_dir, "adaptation": artifacts.adaptation_dir}[stage](out)
    declared = {Path(p).name for p in st["outs"] + st.get("metrics", []) if f"/{stage}/" in p}
    assert declared == written_files(folder)
    if stage != "robustness":
        assert str(artifacts.recordings_dir(OUT, stage)) in st["outs"]


def test_case_stage_outputs_list_every_file(cases_out):
    out = cases_out[0]
    st = STAGES["control_case1"]
    declared = {Path(p).name for p in st["outs"] + st.get("metrics", []) if "/control/case1/" in p}
    assert declared == written_files(artifacts.control_dir(out, 1))


def test_params_equal_the_conf_defaults():
    """dvc passes params.yaml's knobs on the command line: each equals its conf/ default, so a stage run
    by hand and one run by dvc compute the same thing."""
    cfg = compose_config("monte_carlo")
    for section in ("controller", "mc"):
        for key, value in flat(PARAMS[section], section):
            assert OmegaConf.select(cfg, key) == value, key
    assert OmegaConf.select(compose_config("dataset"), "dataset.split") == PARAMS["dataset"]["split"]
    assert OmegaConf.select(compose_config("train_den"), "den.max_epochs") == PARAMS["den"]["max_epochs"]
    assert OmegaConf.select(compose_config("train_dkn"), "dkn.max_epochs") == PARAMS["dkn"]["max_epochs"]
    for section, group_ in (("dkn_multistep", "multistep"), ("dkn_bz", "input_network")):
        cfg = compose_config("train_dkn", [f"dkn={group_}"])
        for key, value in flat(PARAMS[section], "dkn"):
            assert OmegaConf.select(cfg, key) == value, (section, key)
    for stage in ("robustness", "capture", "adaptation"):
        cfg = compose_config(stage)
        for key, value in flat(PARAMS[stage], stage):
            assert OmegaConf.select(cfg, key) == value, key
    sim = compose_config("simulate").sim
    assert (sim.num_trajectories, sim.steps) == (PARAMS["sim"]["num_trajectories"], PARAMS["sim"]["steps"])


def flat(d: dict, prefix: str):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from flat(v, f"{prefix}.{k}")
        else:
            yield f"{prefix}.{k}", v


@pytest.mark.parametrize("name", list(STAGES))
def test_every_param_a_stage_declares_reaches_its_command(name):
    """`dvc exp run -S key=value` must change what the stage computes: every scalar knob of a declared
    params section is passed on the command line (key=${key}, or for a model variant's section the dkn key it
    sets, dkn.horizon=${dkn_multistep.horizon}); and a stage passes no knob it does not declare."""
    st = STAGES[name]
    declared = [p for p in st.get("params", []) if p != "seed"]
    passed = set(re.findall(r"[a-z_.]+=\$\{([a-z_.]+)\}", st["cmd"]))
    wanted = {k for p in declared for k, _ in (flat(PARAMS[p], p) if isinstance(PARAMS.get(p), dict)
                                                else [(p, None)])}
    assert wanted == passed - {"out_dir", "seed", "item.l", "item.d", "item.seed"}, name


def test_the_small_results_are_in_git_and_the_rest_in_dvc():
    """Every stage's metrics.json, the tables (with the report's figures), the claims, the metrics folder and the
    report are cache: false outputs that git tracks (`dvc metrics show` on a fresh clone prints the folder: the only
    metrics); a parquet, a checkpoint, an export or a recording never is."""
    metrics = {m for st in STAGES.values() for m in st.get("metrics", [])}
    assert metrics == {f"{OUT}/metrics"} <= UNCACHED
    assert len([p for p in UNCACHED if p.endswith("metrics.json")]) >= 15
    assert {f"{OUT}/tables", f"{OUT}/report.md", f"{OUT}/claims.json"} <= UNCACHED
    assert not [p for p in UNCACHED if p.endswith((".parquet", ".ckpt", ".npz", ".rrd")) or "recordings" in p]
    concrete = [p.replace("${out_dir}", PARAMS["out_dir"]).replace("${item.l}", "3").replace("${item.d}", "30")
                .replace("${item.seed}", "1") for p in UNCACHED]
    probe = [c if "." in c.rsplit("/", 1)[-1] else c + "/a_file.csv" for c in concrete]   # a folder: a file in it
    ignored = _ignored(probe)
    assert ignored == [], ignored
    cached = ["outputs/models/den_l3/den.npz", "outputs/monte_carlo/episodes.parquet", "outputs/dataset/train.parquet",
              "outputs/seeds/seed1/monte_carlo/metrics.json"]
    assert _ignored(cached) == cached


def _ignored(paths: list[str]) -> list[str]:
    """Which of ``paths`` the repository's root .gitignore ignores (in a scratch repository: no workspace's own
    outputs/**/.gitignore files in the way)."""
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        subprocess.run(["git", "init", "-q", d], check=True)
        (Path(d) / ".gitignore").write_text((ROOT / ".gitignore").read_text())
        res = subprocess.run(["git", "-C", d, "check-ignore", "--no-index", *paths], capture_output=True, text=True)
    return res.stdout.split()


def test_no_two_stages_write_the_same_path_or_one_inside_the_other():
    """DVC refuses a pipeline whose outputs overlap (and reproducing the outer one would delete the inner's)."""
    outs = [(f"{name}@{item}", o) for name, st in STAGES.items() for item in matrix_items(st) for o in _outs(st, item)]
    clashes = [(a, pa, b, pb) for i, (a, pa) in enumerate(outs) for b, pb in outs[i + 1:]
               if a != b and (covers(pa, pb) or covers(pb, pa))]
    assert not clashes, clashes[:3]
