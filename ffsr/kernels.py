"""The same bytes on any x86-64 CPU with AVX2: the numerical kernels every stage runs, pinned before numpy or torch
load (docs/reproducibility.md).

OpenBLAS (numpy's and scipy's), MKL (torch's BLAS), torch's own vectorised kernels (ATen), oneDNN and numpy's SIMD
dispatch each choose their code by the CPU they find at run time: on this project's AVX-512 machine OpenBLAS takes
its SkylakeX kernels, on an AVX2 machine its Haswell ones, and the simulate stage's parquet already differs in the
last bits (measured: docs/reproducibility.md). :func:`pin` makes them all take the AVX2 (x86-64-v3) code, which
every x86-64 CPU since 2013 (Haswell, Zen) runs, and MKL's strict conditional numerical reproducibility, which also
makes its results independent of the thread count. OpenBLAS has no such mode: its thread count, the machine's cores
by default, changes the bits of a large least-squares fit (EDMDc's), so it runs on one thread. It only sets
environment variables, so it must run before the libraries load: ``pipelines/__init__.py`` calls it first thing,
and the study workers inherit the environment.

``FFSR_KERNELS=native`` leaves every library to its own choice (faster on some CPUs, other bytes). A CPU without
AVX2 and FMA (or not x86-64) cannot run the pinned code: the stages then run natively after one line on stderr
saying their outputs will match ``dvc.lock`` in value, not in bytes. This module imports nothing heavy.
"""
from __future__ import annotations

import os
import platform
import sys
from pathlib import Path

FLOOR = ("avx2", "fma")           # /proc/cpuinfo flags of x86-64-v3 that the pinned kernels need
PINNED = {
    "OPENBLAS_CORETYPE": "Haswell",             # OpenBLAS (numpy, scipy): its AVX2 kernels
    "MKL_CBWR": "AVX2,STRICT",                  # MKL (torch's BLAS): the AVX2 path, the same for any thread count
    "MKL_ENABLE_INSTRUCTIONS": "AVX2",
    "ATEN_CPU_CAPABILITY": "avx2",              # torch's own kernels
    "ONEDNN_MAX_CPU_ISA": "AVX2",               # torch's oneDNN
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",   # numpy's SIMD dispatch beyond x86-64-v3
    "OPENBLAS_NUM_THREADS": "1",                # OpenBLAS splits a product by its thread count (= the cores)
}
_SAID = "FFSR_KERNELS_SAID"       # set once the line is printed, so the workers stay quiet


def _cpuinfo(field: str, cpuinfo: Path = Path("/proc/cpuinfo")) -> str | None:
    """The first ``field`` of Linux's /proc/cpuinfo, or None where it cannot be read."""
    try:
        for line in cpuinfo.read_text().splitlines():
            if line.startswith(field):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def cpu_flags(cpuinfo: Path = Path("/proc/cpuinfo")) -> set[str]:
    """The CPU's feature flags (Linux; empty where they cannot be read)."""
    return set((_cpuinfo("flags", cpuinfo) or "").split())


def state(environ=os.environ, flags: set[str] | None = None) -> str:
    """``pinned`` (the AVX2 kernels), ``native`` (FFSR_KERNELS=native) or ``unsupported`` (a CPU below the floor)."""
    if environ.get("FFSR_KERNELS", "avx2") == "native":
        return "native"
    flags = cpu_flags() if flags is None else flags
    if platform.machine() not in ("x86_64", "AMD64") or not set(FLOOR) <= flags:
        return "unsupported"
    return "pinned"


def pin(environ=os.environ, flags: set[str] | None = None) -> str:
    """Pin the kernels in ``environ`` (module docstring); the state it leaves (:func:`state`)."""
    if environ.get("FFSR_KERNELS", "avx2") not in ("avx2", "native"):
        print(f"error: FFSR_KERNELS: must be avx2 (the default) or native, got {environ['FFSR_KERNELS']!r}",
              file=sys.stderr)
        sys.exit(2)
    s = state(environ, flags)
    if s == "pinned":
        environ.update(PINNED)
    elif s == "unsupported" and not environ.get(_SAID):
        environ[_SAID] = "1"
        print(f"ffsr: this CPU ({platform.machine()}) lacks {'/'.join(FLOOR).upper()}: the stages run on its own "
              "kernels, so their outputs match dvc.lock in value (python -m pipelines.verify), not in bytes",
              file=sys.stderr)
    return s


def cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str:
    """The CPU's model name (Linux's ``model name``; ``platform.processor()`` elsewhere)."""
    return _cpuinfo("model name", cpuinfo) or platform.processor() or platform.machine()


def machine(environ=os.environ) -> dict:
    """What a measured time was measured on: the CPU's model, its widest SIMD level (AVX-512, AVX2 or below), the
    cores this process may use and the kernels' state (:func:`state`)."""
    flags = cpu_flags()
    simd = "AVX-512" if "avx512f" in flags else "AVX2" if set(FLOOR) <= flags else "below AVX2" if flags else "unknown"
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cpu": cpu_model(), "simd": simd, "cores": cores, "kernels": state(environ, flags)}
