"""What every benchmark returns: its rows (one dict per variant measured) and a printable table."""
from __future__ import annotations

import gc
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np


@dataclass
class BenchResult:
    """``title``, rows of measurements (``first``: the column naming the variant), and further tables."""

    title: str
    rows: list[dict]
    first: str
    more: list["BenchResult"] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def text(self) -> str:
        cols = list(dict.fromkeys(k for r in self.rows for k in r if k != self.first))
        width = max([len(self.first)] + [len(str(r.get(self.first, ""))) for r in self.rows]) + 2
        w = {c: max(12, len(c) + 2) for c in cols}
        lines = [self.title, f"{self.first:<{width}}" + "".join(f"{c:>{w[c]}}" for c in cols)]
        for r in self.rows:
            cells = "".join(f"{r[c]:>{w[c]}.4g}" if isinstance(r.get(c), float) else f"{str(r.get(c, '')):>{w[c]}}"
                            for c in cols)
            lines.append(f"{str(r[self.first]):<{width}}" + cells)
        return "\n\n".join(["\n".join(lines)] + [m.text() for m in self.more] + self.notes)


_STAT = "/proc/stat"
_BUSY = (0, 1, 2, 5, 6, 7)   # user nice system irq softirq steal: the busy fields of /proc/stat's "cpu" line


def _cpu_ticks(path: str = _STAT) -> np.ndarray | None:
    try:
        with open(path) as f:
            fields = f.readline().split()
    except OSError:
        return None
    return np.array([int(v) for v in fields[1:9]], dtype=np.int64) if fields[:1] == ["cpu"] else None


class CpuSteal:
    """While the block runs: the share of this machine's busy CPU time that the hypervisor gave to other guests
    (Linux's "steal" ticks of /proc/stat over its busy ticks). On a shared VM that share is how far the timings
    of the block are the neighbours' too; ``share`` stays None where /proc/stat is missing."""

    def __init__(self, path: str = _STAT):
        self.path, self.share = path, None

    def __enter__(self) -> "CpuSteal":
        self.before = _cpu_ticks(self.path)
        return self

    def __exit__(self, *exc) -> None:
        after = _cpu_ticks(self.path)
        if self.before is None or after is None:
            return
        d = after - self.before
        busy = int(d[list(_BUSY)].sum())
        self.share = float(d[7]) / busy if busy > 0 else 0.0

    def note(self) -> list[str]:
        if self.share is None:
            return []
        return [f"CPU steal during this run: {100 * self.share:.1f} % of the busy time went to other guests of this "
                "machine (/proc/stat); above a few per cent the timings carry their load, so compare only the ratios "
                "measured side by side"]


def best_of(fn: Callable[[], None], repeats: int = 3) -> float:
    """Shortest of ``repeats`` wall times [s] of fn()."""
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def per_call_us(fn: Callable[[], object], n: int = 2000) -> float:
    fn()
    return best_of(lambda: [fn() for _ in range(n)]) / n * 1e6


def stats_ms(seconds: np.ndarray) -> dict:
    ms = 1e3 * np.asarray(seconds)
    return {"mean_ms": float(ms.mean()), "p50_ms": float(np.percentile(ms, 50)),
            "p99_ms": float(np.percentile(ms, 99)), "max_ms": float(ms.max()), "n": int(len(ms))}


def timed(solve: Callable, items) -> tuple[list, np.ndarray]:
    """solve(item) for each item with the garbage collector off: (results, wall times [s])."""
    out, times = [], []
    gc.disable()
    try:
        for x in items:
            t0 = time.perf_counter()
            out.append(solve(x))
            times.append(time.perf_counter() - t0)
    finally:
        gc.enable()
    return out, np.array(times)


def timed_episode(nominal, plant, case, controller, steps: int):
    """One closed-loop episode of ``case`` on a fresh plant from its start, timed with the garbage collector off:
    (the EpisodeResult, its wall time [s])."""
    from ffsr.episode import run_episode
    from ffsr.references import EEPath
    from ffsr.sim import Simulator

    sim = Simulator.of(nominal, plant)
    sim.reset(case.theta0)
    gc.collect()
    gc.disable()
    try:
        t0 = time.perf_counter()
        res = run_episode(sim, controller, EEPath.from_case(case), steps)
        return res, time.perf_counter() - t0
    finally:
        gc.enable()
