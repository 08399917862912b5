"""`python -m pipelines.verify`: did this workspace reproduce the committed run? One line per stage of dvc.lock:

    simulate            identical
    train_den@3         equal within tolerance (largest relative difference 2.1e-13 at ...)
    train_dkn@30        within training noise (all 9 metrics inside the prediction interval of the 3 ...)
    monte_carlo         differs (outputs/monte_carlo/summary.csv:all/tfo_mpc/rmse_mean: ...)

DVC says which outputs' hashes differ from dvc.lock (``dvc status``); where they do, the stage's numbers
(``ffsr.verify.numbers``) are compared with the committed ``reference/<stage>.json`` at ``ffsr.verify.RTOL``; where
they differ and the stage also ran on other training seeds' models (``ffsr.verify.seed_family``), its metrics are
checked against the committed seeds' spread (``ffsr.verify.within_training_noise``, the rule in the line).
Exit status 0 when every stage reproduced (identically, within tolerance or within training noise), 1 when one differs or has other
bytes and no reference to compare with ("not verified"), 2 for bad input (no outputs, an unreadable output).
``verify.refresh=true`` writes the reference of a workspace whose outputs equal dvc.lock's (after a `dvc repro`
that is to be committed).

"The committed run" is git's ``HEAD:dvc.lock`` where the workspace is a git clone: ``dvc repro`` rewrites the
workspace's dvc.lock with the hashes of what it just made, so that file alone would call every rerun identical.
An output differs when its hash in the workspace's dvc.lock is not the committed one, or when DVC finds the file
itself changed since.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import yaml
from omegaconf import DictConfig

from ffsr.config import ConfigError, VerifySettings
from ffsr.io import MissingInputError, atomic_write_text
from ffsr.verify import Verdict, compare, numbers, seed_family, within_training_noise
from pipelines._app import entry, launch, settings

NOT_NUMBERS = ("recordings/",)   # outputs that change every run by design (their ids); they count as identical


def committed_lock(root: Path) -> str:
    """The committed dvc.lock: git's HEAD version in a git work tree that tracks it, else the file itself."""
    git = subprocess.run(["git", "-C", str(root), "show", "HEAD:./dvc.lock"], capture_output=True, text=True)
    return git.stdout if git.returncode == 0 else workspace_lock(root)


def workspace_lock(root: Path) -> str:
    lock = root / "dvc.lock"
    if not lock.is_file():
        raise MissingInputError(f"missing input {lock} (the committed run: nothing to verify against)")
    return lock.read_text()


def out_hashes(lock_text: str) -> dict[str, dict[str, str | None]]:
    """stage -> {output path (relative to the project root): its md5}, in the lock's order."""
    stages = (yaml.safe_load(lock_text) or {}).get("stages", {})
    return {name: {o["path"]: o.get("md5") for o in st.get("outs", [])} for name, st in stages.items()}


def relocked_outs(committed: dict, here: dict) -> dict[str, dict[str, str]]:
    """stage -> {output: "rerun with other bytes"} where the workspace's dvc.lock (``here``) holds another hash than
    the committed one (what ``dvc repro`` leaves behind after a run that did not reproduce the bytes)."""
    out: dict[str, dict[str, str]] = {}
    for st, outs in committed.items():
        for o, h in outs.items():
            if here.get(st, {}).get(o, h) != h:
                out.setdefault(st, {})[o] = "rerun with other bytes"
    return out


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


def verdict(root: Path, stage: str, outs: list[str], changed: dict[str, str], reference: Path,
            stages: list[str] | None = None) -> Verdict:
    missing = [o for o in outs if not (root / o).exists()]
    if missing:
        return Verdict(stage, "differs", f"missing {', '.join(missing)}")
    differ = [o for o, how in changed.items() if how != "not in cache" and not any(n in o for n in NOT_NUMBERS)]
    if not differ:
        return Verdict(stage, "identical")
    ref_file = reference / f"{stage}.json"
    if not ref_file.is_file():
        return Verdict(stage, "not verified", f"other bytes than dvc.lock's, and no {ref_file.relative_to(root)} "
                                              "to compare the numbers with")
    got = numbers(root, outs)
    ok, detail = compare(json.loads(ref_file.read_text()), got)
    if ok:
        return Verdict(stage, "equal within tolerance", detail)
    family = [reference / f"{st}.json" for st in seed_family(stage, stages or [stage])]
    if len(family) > 1 and all(f.is_file() for f in family):
        noise, why = within_training_noise([json.loads(f.read_text()) for f in family], got)
        return Verdict(stage, "within training noise", why) if noise else Verdict(stage, "differs",
                                                                                  f"{detail}; {why}")
    return Verdict(stage, "differs", detail)


def run(cfg: DictConfig) -> list[Verdict]:
    s = settings(cfg, VerifySettings)
    root = Path(s.root).resolve()
    reference = root / s.reference
    # the reference is written from the run about to be committed: the workspace's own dvc.lock
    here = out_hashes(workspace_lock(root))
    committed = here if s.refresh else out_hashes(committed_lock(root))
    stages = {st: list(outs) for st, outs in committed.items()}
    if not any((root / o).exists() for outs in stages.values() for o in outs):
        raise MissingInputError(f"no outputs of dvc.lock in {root} (run `dvc repro` first)")
    changed = changed_outs(root)
    if s.refresh:
        return refresh(root, stages, changed, reference)
    for st, outs in relocked_outs(committed, here).items():
        changed[st] = outs | changed.get(st, {})      # DVC's own word first where it has one
    verdicts = [verdict(root, st, outs, changed.get(st, {}), reference, list(stages)) for st, outs in stages.items()]
    width = max(len(v.stage) for v in verdicts)
    print("\n".join(v.line(width) for v in verdicts))
    if any(v.state in ("differs", "not verified") for v in verdicts):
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
