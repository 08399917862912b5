"""`python -m pipelines.check`: does this machine reproduce the committed run? A slice of the chain in minutes.

Reruns the stages of ``check.stages`` (simulate, dataset, train_den@1 and train_dkn@30 by default) with the commands
dvc.yaml gives them, into ``check.scratch``/outputs in place of out_dir, each reading what the one before wrote, and
judges each against the committed run (git's ``HEAD:dvc.lock`` and ``reference/``) as ``python -m pipelines.verify``
does a workspace (``check.prefix`` runs every stage behind an emulator: ``check.prefix="qemu-x86_64 -cpu Haswell"``
checks another CPU):

    simulate          identical                          16 s
    train_den@1       differs (outputs/models/den_l1/metrics.json:test_rmse_one_step: ...)   160 s

identical where every output's hash is the committed one (DVC's md5, a folder's as DVC computes it); otherwise equal
within tolerance, within training noise, or differs with the first number that does (``ffsr.verify``). The last line
names the machine and the total time. Nothing of the workspace is touched: the scratch folder is emptied first and
left for a look. Exit status 0 when every stage reproduced, 1 when one did not, 2 for bad input (a stage dvc.yaml
does not have, no committed run, a stage that fails).
"""
from __future__ import annotations

import hashlib
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

from omegaconf import DictConfig

from ffsr.config import CheckSettings, ConfigError, VerifySettings
from ffsr.io import MissingInputError
from pipelines._app import entry, launch, settings
from pipelines.verify import NOT_NUMBERS, committed_lock, out_hashes, verdict


def md5_of(path: Path) -> str | None:
    """DVC's md5 of an output: a file's content md5, a folder's ``<md5>.dir`` over its files; None where missing."""
    if path.is_file():
        return hashlib.md5(path.read_bytes()).hexdigest()
    if not path.is_dir():
        return None
    from dvc_data.hashfile.hash_info import HashInfo
    from dvc_data.hashfile.meta import Meta
    from dvc_data.hashfile.tree import Tree

    tree = Tree()
    for f in sorted(p for p in path.rglob("*") if p.is_file()):
        tree.add(tuple(f.relative_to(path).parts), Meta(size=f.stat().st_size),
                 HashInfo("md5", hashlib.md5(f.read_bytes()).hexdigest()))
    tree.digest()
    return tree.hash_info.value


def stage_commands(root: Path, names: list[str]) -> dict[str, str]:
    """Each stage's command as dvc.yaml resolves it (its params filled in); a ConfigError naming one it lacks."""
    from dvc.repo import Repo
    from dvc.stage.exceptions import StageNotFound

    out = {}
    with Repo(str(root)) as repo:
        for name in names:
            try:
                (stage,) = repo.stage.collect(f"{root / 'dvc.yaml'}:{name}")
            except (StageNotFound, ValueError) as e:
                raise ConfigError(f"check.stages: {name} is not a stage of dvc.yaml ({type(e).__name__})") from None
            out[name] = stage.cmd
    return out


ONE_PROCESS = {"simulate": "sim.excitation.workers=1", "monte_carlo": "mc.workers=1", "model_swap": "mc.workers=1",
               "robustness": "robustness.workers=1", "capture": "capture.workers=1", "adaptation": "adaptation.workers=1",
               "tune": "tune.workers=1"}


def behind(prefix: str, stage: str, cmd: str) -> str:
    """``cmd`` run by this check's interpreter behind ``prefix``. An emulator (qemu-user) emulates one process: a worker
    the stage spawned would run natively, so a stage with workers runs in one process behind it (its outputs do not
    depend on the count: each unit is seeded by itself)."""
    if not cmd.startswith("python "):
        return cmd
    cmd = f"{prefix} {shlex.quote(sys.executable)} {cmd[len('python '):]}".strip()
    base = re.sub(r"(_seeds)?@.*$", "", stage)
    return f"{cmd} {ONE_PROCESS[base]}" if prefix and base in ONE_PROCESS else cmd


def run(cfg: DictConfig) -> list:
    s, v = settings(cfg, CheckSettings, VerifySettings)
    root = Path(v.root).resolve()
    committed = out_hashes(committed_lock(root))
    missing = [st for st in s.stages if st not in committed]
    if missing:
        raise MissingInputError(f"the committed dvc.lock has no {', '.join(missing)} (nothing to check against)")
    commands = stage_commands(root, list(s.stages))
    out_dir = str(cfg.out_dir)
    scratch = Path(s.scratch).resolve()
    if scratch == root or (scratch / out_dir).resolve() == (root / out_dir).resolve():
        raise ConfigError(f"check.scratch: {scratch} would overwrite the workspace's outputs")
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir(parents=True)
    verdicts, total = [], 0.0
    width = max(len(st) for st in s.stages)
    for st in s.stages:
        cmd, n = re.subn(rf"(?<=\s)out_dir={re.escape(out_dir)}(?=\s|$)", f"out_dir={scratch / out_dir}", commands[st])
        if n != 1:   # never run a stage that would write into the workspace's outputs
            raise ConfigError(f"check.stages: {st}'s command does not pass out_dir={out_dir} once: {commands[st]}")
        cmd = behind(s.prefix, st, cmd)
        print(f"{st}: {cmd}", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        res = subprocess.run(cmd, shell=True, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        wall = time.perf_counter() - t0
        total += wall
        if res.returncode != 0:
            tail = (res.stderr.strip().splitlines() or ["no message"])[-1]
            raise MissingInputError(f"check: {st} failed (exit {res.returncode}): {tail}")
        outs = list(committed[st])
        changed = {o: "modified" for o, h in committed[st].items()
                   if not any(n in o for n in NOT_NUMBERS) and md5_of(scratch / o) != h}
        got = verdict(scratch, st, outs, changed, root / v.reference, list(committed))
        verdicts.append(got)
        print(f"{got.line(width)}  [{wall:.0f} s]", flush=True)
    from ffsr.kernels import machine
    m = machine()
    where = f"behind `{s.prefix}` on" if s.prefix else "on"
    print(f"{len(verdicts)} stages in {total:.0f} s {where} {m['cpu']} ({m['simd']}, {m['cores']} cores, kernels "
          f"{m['kernels']}); scratch: {scratch}")
    if any(x.state in ("differs", "not verified") for x in verdicts):
        sys.exit(1)
    return verdicts


main = entry(run, "check", timed=False)

if __name__ == "__main__":
    launch(main, "check")
