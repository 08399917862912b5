"""Collect the split study into docs/split_study.csv (tracked in git; the tables stage reports it).

The study is four `dvc exp run`s of the training stages (docs/learning.md lists the commands): the
trajectory split and the window split on the default data, and the trajectory split with 2x and 5x the
trajectories, all at the same reduced epochs. This reads their params and the models' metrics from
`dvc exp show --json` in ``repo=`` (default: this repository) and writes one row per experiment x model.

    python -m pipelines.split_study [repo=PATH] [out=docs/split_study.csv]
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ("traj-1x", "window-1x", "traj-2x", "traj-5x")
MODEL = re.compile(r"models/(den_l\d+|dkn_d\d+)/metrics\.json$")
# the 2x and 5x runs retrain only these; other metrics files in their commits are the workspace's leftovers
ONLY = {"traj-2x": ("den_l3", "dkn_d30"), "traj-5x": ("den_l3", "dkn_d30")}
TEST = {"den": "test_rmse_one_step", "dkn": "test_rmse_multistep"}
TRAIN = {"den": "train_rmse_one_step", "dkn": "train_rmse_multistep"}


def experiments(show: list) -> dict[str, dict]:
    """name -> the experiment's data (params, metrics) from `dvc exp show --json`."""
    found = {}
    for base in show:
        for exp in base.get("experiments") or []:
            for rev in exp.get("revs") or []:
                if rev.get("name") in EXPERIMENTS and rev.get("data"):
                    found[rev["name"]] = rev["data"]
    return found


def rows(name: str, data: dict) -> list[dict]:
    p = data["params"]["params.yaml"]["data"]
    out = []
    for path, m in sorted(data["metrics"].items()):
        hit = MODEL.search(path)
        if not hit or "data" not in m:
            continue
        model = hit.group(1)
        if name in ONLY and model not in ONLY[name]:
            continue
        kind = model[:3]
        out.append({"experiment": name, "split": p["dataset"]["split"], "trajectories": p["sim"]["num_trajectories"],
                    "den_max_epochs": p["den"]["max_epochs"], "dkn_max_epochs": p["dkn"]["max_epochs"], "model": model,
                    "test_rmse": m["data"][TEST[kind]], "train_rmse": m["data"][TRAIN[kind]]})
    return out


def main(argv: list[str]) -> int:
    args = dict(a.split("=", 1) for a in argv if "=" in a)
    repo, target = Path(args.get("repo", ROOT)), Path(args.get("out", ROOT / "docs" / "split_study.csv"))
    res = subprocess.run([sys.executable, "-m", "dvc", "exp", "show", "--json"], cwd=repo, capture_output=True,
                         text=True)
    if res.returncode != 0:
        print(f"error: dvc exp show in {repo}: {res.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
        return 2
    found = experiments(json.loads(res.stdout))
    missing = [e for e in EXPERIMENTS if e not in found]
    if missing:
        print(f"error: experiments {missing} not found in {repo} (run them first: docs/learning.md)", file=sys.stderr)
        return 2
    table = pd.DataFrame([r for e in EXPERIMENTS for r in rows(e, found[e])])
    table.to_csv(target, index=False, float_format="%.6g")
    print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
