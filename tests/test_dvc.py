"""dvc.yaml stays consistent with the code and the configs (no dvc run needed)."""
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent


def test_stages_modules_and_deps_exist():
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    assert list(stages) == ["simulate", "dataset", "train_den", "train_dkn", "tables"]
    for name, st in stages.items():
        module = st["cmd"].split("-m ")[1].split()[0]
        assert (ROOT / (module.replace(".", "/") + ".py")).is_file(), name
        for dep in st["deps"]:
            if not dep.startswith("${out_dir}"):
                assert (ROOT / dep).exists(), (name, dep)


def test_matrix_matches_tables_config():
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    tables = yaml.safe_load((ROOT / "conf" / "tables" / "default.yaml").read_text())
    assert params["ablation"]["den_layers"] == tables["den_layers"]
    assert params["ablation"]["dkn_dims"] == tables["dkn_dims"]
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    deps = " ".join(stages["tables"]["deps"])
    assert all(f"den_l{l}/" in deps for l in tables["den_layers"])
    assert all(f"dkn_d{d}/" in deps for d in tables["dkn_dims"])
