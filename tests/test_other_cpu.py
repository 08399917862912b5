"""The same bytes on a CPU this machine is not: simulate -> dataset -> a tiny train_den and train_dkn -> a short case 1
on the compiled step, natively and under ``qemu-x86_64 -cpu Haswell`` (an emulated Intel Haswell: AVX2 and FMA, no
AVX-512, whose CPUID every library believes), compared byte for byte (docs/reproducibility.md).

Where the two CPUs' vendors or SIMD levels differ, every library that picks its code by the CPU gets a chance to
differ; this test is what found MKL's products (its code per vendor, whatever MKL_CBWR asks) and torch's square root
and logarithm (MKL's vector math) moving the trained models, and keeps them out (``ffsr.learn.exact``). It runs one
process per stage (qemu-user emulates one process: a worker it spawned would run natively)."""
from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pandas as pd
import pytest

from ffsr import kernels
from tests.conftest import TINY_DATA, TINY_DEN, TINY_DKN
from tests.stage_utils import CLOCK, TINY_SIM, run_cli

QEMU = shutil.which("qemu-x86_64")
CASE = ["controller.jacobian=den_l3", "controller.model=dkn_d16", "case.duration=0.5", "record.enabled=false",
        "controller.backend=numba", "readings.models=[]", "readings.gains=[]"]
STAGES = (("simulate", [*TINY_SIM, *TINY_DATA]), ("dataset", []), ("train_den", [*TINY_DEN, "den.blas_threads=2"]),
          ("train_dkn", [*TINY_DKN, "dkn.blas_threads=2"]), ("control_case1", CASE))
FILES = ("sim/trajectories.parquet", "sim/summary.json", "dataset/train.parquet", "dataset/test.parquet",
         "dataset/stats.json", "models/den_l3/den.npz", "models/den_l3/metrics.json", "models/den_l3/logs/metrics.csv",
         "models/dkn_d16/dkn.npz", "models/dkn_d16/metrics.json", "models/dkn_d16/logs/metrics.csv",
         "control/case1/metrics.csv", "control/case1/error.csv")
SERIES = tuple(f"control/case1/timeseries_{m}.parquet" for m in ("tfo_mpc", "dk_mpc", "dk_fosmc", "exp_ctfosmc"))


def chain(out: Path, prefix: list[str]) -> None:
    for stage, args in STAGES:
        res = run_cli(f"pipelines.{stage}", f"out_dir={out}", *args, prefix=prefix)
        assert res.returncode == 0, (stage, res.stderr[-3000:])


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slow
@pytest.mark.skipif(QEMU is None, reason="qemu-x86_64 is not installed (Debian: apt-get install qemu-user)")
@pytest.mark.skipif(kernels.state() != "pinned", reason="this CPU cannot run the pinned AVX2 kernels")
def test_an_emulated_haswell_gives_this_cpus_bytes(tmp_path):
    chain(tmp_path / "native", [])
    chain(tmp_path / "haswell", [QEMU, "-cpu", "Haswell"])
    differ = [f for f in FILES if digest(tmp_path / "native" / f) != digest(tmp_path / "haswell" / f)]
    assert not differ, differ
    for f in SERIES:        # every series but the controllers' wall clock
        a, b = (pd.read_parquet(tmp_path / w / f) for w in ("native", "haswell"))
        numbers = [c for c in a.columns if c not in CLOCK]
        pd.testing.assert_frame_equal(a[numbers], b[numbers], check_exact=True)
