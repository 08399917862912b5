"""The same bytes on any x86-64 CPU with AVX2 (``ffsr.kernels``): two CPUs that would choose other kernels,
emulated on this one by forcing each library's choice, give byte-identical data and models once the stages pin
them; without the pin the same two choices give other bytes (so the emulation is real)."""
import hashlib
import os
import subprocess
import sys

import pytest

from ffsr import kernels
from tests.conftest import TINY_DATA, TINY_DEN, TINY_DKN
from tests.stage_utils import TINY_SIM, run_cli

# what an SSE3-era and an AVX2 CPU would choose by themselves: OpenBLAS's core, torch's kernels, MKL's path
CPU_A = {"OPENBLAS_CORETYPE": "Prescott", "ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE"}
CPU_B = {"OPENBLAS_CORETYPE": "Haswell", "ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AUTO"}
FILES = ("sim/trajectories.parquet", "dataset/train.parquet", "dataset/test.parquet", "dataset/stats.json",
         "models/den_l3/den.npz", "models/den_l3/metrics.json", "models/dkn_d16/dkn.npz", "models/dkn_d16/metrics.json")


def chain(out, env, stages=("simulate", "dataset", "train_den", "train_dkn")) -> dict[str, str]:
    args = {"simulate": [*TINY_SIM, *TINY_DATA], "dataset": [], "train_den": TINY_DEN, "train_dkn": TINY_DKN}
    for stage in stages:
        res = run_cli(f"pipelines.{stage}", f"out_dir={out}", *args[stage], env=env)
        assert res.returncode == 0, (stage, res.stderr[-2000:])
    return {f: hashlib.sha256((out / f).read_bytes()).hexdigest() for f in FILES if (out / f).is_file()}


@pytest.mark.slow
@pytest.mark.skipif(kernels.state() != "pinned", reason="this CPU cannot run the pinned AVX2 kernels")
def test_two_cpus_kernel_choices_give_the_same_bytes_once_pinned(tmp_path):
    a, b = chain(tmp_path / "a", CPU_A), chain(tmp_path / "b", CPU_B)
    assert len(a) == len(FILES) and a == b


@pytest.mark.slow
def test_without_the_pin_the_kernel_choice_changes_the_bytes(tmp_path):
    native = {"FFSR_KERNELS": "native"}
    a = chain(tmp_path / "a", native | CPU_A, ("simulate",))
    b = chain(tmp_path / "b", native | CPU_B, ("simulate",))
    assert a["sim/trajectories.parquet"] != b["sim/trajectories.parquet"]


LSTSQ = ("import pipelines, hashlib, numpy as np; r = np.random.default_rng(0); "
         "a, b = r.standard_normal((20000, 97)), r.standard_normal((20000, 91)); "
         "print(hashlib.sha256(np.linalg.lstsq(a, b, rcond=1e-10)[0].tobytes()).hexdigest())")


def lstsq_digest(env: dict) -> str:
    """A least-squares fit of EDMDc's size (``np.linalg.lstsq``, numpy's OpenBLAS) in a fresh process."""
    clean = {k: v for k, v in os.environ.items() if k not in kernels.PINNED and k != "FFSR_KERNELS"}
    r = subprocess.run([sys.executable, "-c", LSTSQ], env=clean | env, capture_output=True, text=True, check=True)
    return r.stdout.strip()


@pytest.mark.skipif(kernels.state() != "pinned", reason="this CPU cannot run the pinned AVX2 kernels")
def test_the_blas_thread_count_the_user_set_changes_no_bit_once_pinned():
    """OpenBLAS splits a product by its thread count: natively one thread and two give other bits (on a machine with
    two cores or more); pinned, both run on one thread."""
    assert lstsq_digest({"OPENBLAS_NUM_THREADS": "1"}) == lstsq_digest({"OPENBLAS_NUM_THREADS": "2"})
    if (os.cpu_count() or 1) >= 2:
        native = {"FFSR_KERNELS": "native"}
        assert (lstsq_digest(native | {"OPENBLAS_NUM_THREADS": "1"})
                != lstsq_digest(native | {"OPENBLAS_NUM_THREADS": "2"}))


def test_the_pin_needs_avx2_and_fma_and_says_so_once(capsys):
    env = {}
    assert kernels.pin(env, {"sse2", "avx"}) in ("unsupported",) and "OPENBLAS_CORETYPE" not in env
    assert "lacks AVX2/FMA" in capsys.readouterr().err
    kernels.pin(env, {"sse2"})
    assert capsys.readouterr().err == ""          # once per run: the workers stay quiet
    env = {}
    if kernels.platform.machine() in ("x86_64", "AMD64"):
        assert kernels.pin(env, {"avx2", "fma", "sse2"}) == "pinned" and env["OPENBLAS_CORETYPE"] == "Haswell"
    assert kernels.pin({"FFSR_KERNELS": "native"}, {"avx2", "fma"}) == "native"
    with pytest.raises(SystemExit):
        kernels.pin({"FFSR_KERNELS": "avx512"}, {"avx2", "fma"})
