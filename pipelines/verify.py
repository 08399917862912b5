"""`python -m pipelines.verify`: did this workspace reproduce the committed run? One line per stage of dvc.lock:

    simulate            identical
    train_den@3         equal within tolerance (largest relative difference 2.1e-13 at ...)
    monte_carlo         differs (outputs/monte_carlo/summary.csv:all/tfo_mpc/rmse_mean: ...)

DVC says which outputs' hashes differ from dvc.lock (``dvc status``); where they do, the stage's numbers
(``ffsr.verify.numbers``) are compared with the committed ``reference/<stage>.json`` at ``ffsr.verify.RTOL``.
Exit status 0 when every stage reproduced (identically or within tolerance), 1 when one differs, 2 for bad
input (no outputs, a missing reference, an unreadable output). ``verify.refresh=true`` writes the reference of a
workspace whose outputs equal dvc.lock's (after a `dvc repro` that is to be committed).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml
from omegaconf import DictConfig

from ffsr.config import ConfigError, VerifySettings
from ffsr.io import InputDataError, MissingInputError, atomic_write_text
from ffsr.verify import Verdict, compare, numbers
from pipelines._app import entry, launch, settings

NOT_NUMBERS = ("recordings/",)   # outputs that change every run by design (their ids); they count as identical


def locked_outs(root: Path) -> dict[str, list[str]]:
    """stage -> its outputs (paths relative to ``root``), in dvc.lock's order."""
    lock = root / "dvc.lock"
    if not lock.is_file():
        raise MissingInputError(f"missing input {lock} (the committed run: nothing to verify against)")
    stages = yaml.safe_load(lock.read_text()).get("stages", {})
    return {name: [o["path"] for o in st.get("outs", [])] for name, st in stages.items()}


def changed_outs(root: Path) -> dict[str, dict[str, str]]:
    """stage -> {output: DVC's word for how it differs from dvc.lock}, from ``dvc status``."""
    from dvc.repo import Repo

    with Repo(str(root)) as repo:
        status = repo.status()
    out: dict[str, dict[str, str]] = {}
    for key, changes in status.items():
        stage = key.rsplit(":", 1)[-1]
        for c in changes:
            if isinstance(c, dict) and "changed outs" in c:
                out.setdefault(stage, {}).update(c["changed outs"])
    return out


def verdict(root: Path, stage: str, outs: list[str], changed: dict[str, str], reference: Path) -> Verdict:
    missing = [o for o in outs if not (root / o).exists()]
    if missing:
        return Verdict(stage, "differs", f"missing {', '.join(missing)}")
    differ = [o for o, how in changed.items() if how != "not in cache" and not any(n in o for n in NOT_NUMBERS)]
    if not differ:
        return Verdict(stage, "identical")
    ref_file = reference / f"{stage}.json"
    if not ref_file.is_file():
        raise MissingInputError(f"missing input {ref_file} (the reference numbers of {stage}: "
                                "python -m pipelines.verify verify.refresh=true on the committed run)")
    ok, detail = compare(json.loads(ref_file.read_text()), numbers(root, outs))
    return Verdict(stage, "equal within tolerance" if ok else "differs", detail)


def run(cfg: DictConfig) -> list[Verdict]:
    s = settings(cfg, VerifySettings)
    root = Path(s.root).resolve()
    reference = root / s.reference
    stages = locked_outs(root)
    if not any((root / o).exists() for outs in stages.values() for o in outs):
        raise MissingInputError(f"no outputs of dvc.lock in {root} (run `dvc repro` first)")
    changed = changed_outs(root)
    if s.refresh:
        return refresh(root, stages, changed, reference)
    verdicts = [verdict(root, st, outs, changed.get(st, {}), reference) for st, outs in stages.items()]
    width = max(len(v.stage) for v in verdicts)
    print("\n".join(v.line(width) for v in verdicts))
    if any(v.state == "differs" for v in verdicts):
        sys.exit(1)
    return verdicts


def refresh(root: Path, stages: dict[str, list[str]], changed: dict, reference: Path) -> list[Verdict]:
    """The reference of a workspace that reproduces dvc.lock: its numbers, one JSON per stage."""
    behind = [st for st, outs in stages.items() if any(not (root / o).exists() for o in outs)
              or any(how != "not in cache" and not any(n in o for n in NOT_NUMBERS) for o, how in changed.get(st, {}).items())]
    if behind:
        raise ConfigError(f"verify.refresh: the outputs of {', '.join(behind)} differ from dvc.lock (dvc repro, or "
                          "dvc commit, first: the reference must be the committed run's)")
    for st, outs in stages.items():
        atomic_write_text(reference / f"{st}.json", json.dumps(numbers(root, outs), indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(stages)} reference files to {reference}")
    return [Verdict(st, "identical") for st in stages]


main = entry(run, "verify", timed=False)

if __name__ == "__main__":
    launch(main, "verify")
