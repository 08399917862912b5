"""Where a closed-loop step's time goes, per controller and per ``controller.backend``, side by side in one run.

Each (controller, model, backend) runs case 1 from the same start with the garbage collector off:

- **clean**, ``repeats`` times, the two backends interleaved run by run: nothing added; the controller's step (mean,
  p99), the plant's time per step (the episode's wall time less the controllers') and the simulated seconds per
  wall second, each the median over the runs; with ``spread`` the range of the runs' mean steps over their median
  (what the machine's noise did to this row).
- **profiled**: the whole step and its parts, each timed directly where it runs (disjoint calls inside the step, a
  call nested in another taken out of the outer one's time): ``model.lift``, the DEN's ``psi``, the QP set-up
  (the rest of the reference layer, the targets with the fractional term, the linear term f, and for B(z) the
  input matrix, the condensed maps and the QP's new H), ``qp.solve``, and on the numba backend ``kernel``: the
  compiled kernels' calls (for a constant B the lift, Psi and the set-up in one call, with daqp the solve too).
  ``between`` is the profiled step less those parts, the Python between them: never negative, since every part
  is timed inside the step's own clock. With a state-dependent input matrix B(z) the parts overlap (the input
  network runs inside the set-up's and the kernel's timers), so ``between`` is not printed for those rows. The
  timers cost about 0.2 us a call; they are not in the clean run.
- **inside the kernel** (numba): what a kernel call is made of, each measured on its own: ``kernel: Psi`` and
  ``kernel: lift`` by the Psi and lift kernels called again, hot, right after each step on the same state (they
  are idempotent), ``kernel: QP solve`` by daqp's own clock of ``daqp_solve`` (its result's solve_time) where
  daqp solves in the kernel. They are not subtracted from anything: a hot call on its own is not the same as its
  share of the step, so the kernel's remaining set-up is not printed.

A second table (``bench_between``) times the compiled step on one state after each of what can run between two
steps, to show what the loop's step pays beyond the same step back to back.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from ffsr.bench.result import BenchResult, timed_episode
from ffsr.cases import ControlSetup
from ffsr.config import CaseSettings, PlantSettings

PARTS = ("lift", "Psi", "QP set-up", "QP solve", "kernel")     # disjoint, inside the step: they and between sum to it
INSIDE_KERNEL = ("kernel: Psi", "kernel: lift", "kernel: QP solve")   # measured on their own, not summed
BACKENDS = ("numpy", "numba")
LOOP_METHODS = ("tfo_mpc", "dk_mpc", "dk_fosmc")


class Clock:
    """Per-step totals [s] of named parts; ``close()`` ends a step."""

    def __init__(self):
        self.now: dict[str, float] = defaultdict(float)
        self.steps: dict[str, list[float]] = defaultdict(list)

    def add(self, part: str, seconds: float) -> None:
        self.now[part] += seconds

    def close(self, parts) -> None:
        for p in parts:
            self.steps[p].append(self.now.get(p, 0.0))
        self.now.clear()

    def timed(self, fn, part: str, minus: str | None = None):
        """fn, its time added to ``part`` (and subtracted from ``minus``: a part timed inside it)."""
        def wrapper(*args, **kwargs):
            before = self.now.get(minus, 0.0) if minus else 0.0
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            inner = (self.now.get(minus, 0.0) - before) if minus else 0.0
            self.add(part, time.perf_counter() - t0 - inner)
            return out
        return wrapper


class Proxy:
    """``inner`` with some methods replaced (a shared model stays untouched)."""

    def __init__(self, inner, **methods):
        self._inner, self._methods = inner, methods

    def __getattr__(self, name):
        return self._methods[name] if name in self._methods else getattr(self._inner, name)


def instrument(c, backend: str, clock: Clock):
    """Timers on controller ``c``'s parts; returns what to call after each step (the numba split's replay)."""
    ref = c.reference
    if c.compiled is None or backend == "numpy":
        psi = clock.timed(ref.model.psi, "Psi")
        ref.model = Proxy(ref.model, psi=psi)
        ref.desired = clock.timed(ref.desired, "QP set-up", minus="Psi")
        if hasattr(c, "qp"):
            c.model = Proxy(c.model, lift=clock.timed(c.model.lift, "lift"))
            c.qp = Proxy(c.qp, solve=clock.timed(c.qp.solve, "QP solve"),
                         update_hessian=clock.timed(c.qp.update_hessian, "QP set-up"))
            for name in ("targets", "solve", "freeze_input"):
                inner = "QP solve" if name == "solve" else None
                setattr(c, name, clock.timed(getattr(c, name), "QP set-up", minus=inner))
        else:
            c.tfo.push = clock.timed(c.tfo.push, "QP set-up")
        return lambda m: None
    from ffsr.control import compiled, compiled_qp

    t = c.compiled
    c.kernel = clock.timed(c.kernel, "kernel")
    if hasattr(c, "qp"):
        c.qp = Proxy(c.qp, solve=clock.timed(c.qp.solve, "QP solve"),
                     update_hessian=clock.timed(c.qp.update_hessian, "QP set-up"))
        if c.varying_input:
            c.maps_kernel = clock.timed(c.maps_kernel, "kernel")
            c.model = Proxy(c.model, input_matrix=clock.timed(c.model.input_matrix, "QP set-up"))
            if t.lifts:
                c.lift_kernel = clock.timed(c.lift_kernel, "kernel")
    if not t.lifts and hasattr(c, "qp"):
        c.model = Proxy(c.model, lift=clock.timed(c.model.lift, "lift"))
    replay_lift = t.lifts and not getattr(c, "varying_input", False)
    z = np.zeros(c.model.d) if replay_lift else None
    in_kernel = getattr(c, "solves_in_kernel", False)

    def replay(m):
        """Psi and the lift again on the step's state, hot, each on its own; daqp's own clock of its solve."""
        if in_kernel:
            clock.add("kernel: QP solve", float(c.qp.result.view(np.float64)[compiled_qp.R_SOLVE_TIME // 8]))
        t0 = time.perf_counter()
        compiled._psi_of(t.slots, m.base_quat, m.theta)
        t1 = time.perf_counter()
        clock.add("kernel: Psi", t1 - t0)
        if replay_lift:
            compiled._lift_of(t.slots, m.theta, m.dtheta, z)
            clock.add("kernel: lift", time.perf_counter() - t1)
    return replay


class Profiled:
    """A controller whose parts are timed each step."""

    def __init__(self, c, backend: str):
        self.inner, self.clock = c, Clock()
        self.after = instrument(c, backend, self.clock)

    def reset(self, m, r):
        self.inner.reset(m, r)

    def step(self, m, r):
        t0 = time.perf_counter()
        u = self.inner.step(m, r)
        self.clock.add("step", time.perf_counter() - t0)
        self.after(m)
        self.clock.close(("step", *PARTS, *INSIDE_KERNEL))
        return u


def _episode(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, method, model, steps, wrap=None):
    c = setup.build(method, plant, model)
    c = wrap(c) if wrap else c
    res, wall = timed_episode(setup.nominal, plant, case, c, steps)
    return res, wall, c


def _us(x) -> tuple[float, float]:
    a = 1e6 * np.asarray(x)
    return float(a.mean()), float(np.percentile(a, 99))


def variants(setup: ControlSetup) -> list[tuple[str, str | None]]:
    """(controller, lifted model or None for controller.model): the loop's controllers, then the MPCs on every
    lifted model with a state-dependent input matrix."""
    out = [(m, None) for m in LOOP_METHODS if m in setup.specs]
    out += [(m, name) for name, model in setup.lifted.items() if model.state_dependent_input
            and name != setup.settings.model for m in ("tfo_mpc", "dk_mpc") if m in setup.specs]
    return out


def _runs_row(runs, steps: int, dt: float) -> dict:
    """The clean runs' medians (each run: its EpisodeResult and wall time) and the spread of their mean steps."""
    means = [1e6 * r.controller_time[:, 0].mean() for r, _ in runs]
    med = lambda xs: float(np.median(xs))  # noqa: E731
    row = {"plant_us": med([1e6 * (w - r.controller_time.sum()) / steps for r, w in runs]),
           "step_us": med(means), "step_p99": med([_us(r.controller_time[:, 0])[1] for r, _ in runs]),
           "sim_s_per_wall_s": med([steps * dt / w for _, w in runs])}
    if len(runs) > 1:
        row["spread"] = (max(means) - min(means)) / row["step_us"]
    return row


def bench_loop(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, steps: int,
               repeats: int = 1) -> BenchResult:
    """Per variant: ``repeats`` clean episodes per backend, the backends interleaved run by run (a slow phase of the
    machine hits both), their medians; then one profiled episode per backend for the split."""
    rows = []
    for method, model in variants(setup):
        setups = {b: setup.with_settings(setup.settings.replace(backend=b)) for b in BACKENDS}
        for s in setups.values():
            _episode(s, plant, case, method, model, 5)                # the kernels loaded, the caches warm
        runs = {b: [] for b in BACKENDS}
        for _ in range(repeats):
            for b, s in setups.items():
                runs[b].append(_episode(s, plant, case, method, model, steps)[:2])
        for backend, s in setups.items():
            _, _, prof = _episode(s, plant, case, method, model, steps, lambda c: Profiled(c, backend))
            clean = _runs_row(runs[backend], steps, plant.dt)
            row = {"variant": f"{method} @ {model or s.settings.model}", "backend": backend,
                   "plant_us": clean.pop("plant_us")}
            steps_of = {p: np.asarray(prof.clock.steps[p]) for p in ("step", *PARTS, *INSIDE_KERNEL)}
            for p in PARTS + (INSIDE_KERNEL if backend == "numba" else ()):
                row[f"{p}_us"], row[f"{p}_p99"] = _us(steps_of[p])
            if not nested(s, model):
                between = steps_of["step"] - sum(steps_of[p] for p in PARTS)
                row["between_us"], row["between_p99"] = _us(between)
            row["profiled step_us"] = _us(steps_of["step"])[0]
            rows.append(row | clean)
    by = {(r["variant"], r["backend"]): r for r in rows}
    for r in rows:
        r["speedup"] = by[(r["variant"], "numpy")]["step_us"] / r["step_us"]
    title = (f"closed-loop step on case {case.id}, {steps} steps, QP {setup.settings.mpc.qp_solver}, gc off [us per step; "
             f"mean and p99, medians of {repeats} clean run{'s' * (repeats > 1)} per backend, interleaved"
             f"{'; spread = (max - min) / median of their means' if repeats > 1 else ''}; speedup = numpy's step / "
             "this step]")
    notes = (["between: not printed for a state-dependent input matrix B(z): its input network and lift run inside the "
              "QP set-up's and the kernel's timers, so the parts overlap and the step less the parts is no time of its "
              "own"] if any(nested(setup, m) for _, m in variants(setup)) else [])
    return BenchResult(title, rows, "variant", [bench_between(setup, plant, case), compile_times()], notes)


def nested(setup: ControlSetup, model: str | None) -> bool:
    """Whether the profiled parts of a variant on ``model`` overlap (a state-dependent input matrix), so that the step
    less its parts measures nothing."""
    return bool(setup.lifted[model or setup.settings.model].state_dependent_input)


BETWEEN = ("back to back", "after the plant's step", "after as long a spin", "after a 64 MiB rewrite")


def bench_between(setup: ControlSetup, plant: PlantSettings, case: CaseSettings, blocks: int = 60,
                  backend: str = "numba") -> BenchResult:
    """Why the loop's step costs more than the same step back to back: each controller, warmed by 300 steps of case 1,
    steps case 1's start state again and again, right after each of: nothing, the plant's step (what the loop runs between two steps), a busy wait as
    long as that step (time passing, none of our memory touched), a rewrite of 64 MiB (every cache emptied). The
    four are interleaved block by block; median and min [us]. Where the spin costs as much as the plant's step,
    what the step pays in the loop is the time between steps (the weights leaving the cache to other work, on a
    shared machine the neighbours'), not the plant's memory traffic."""
    from ffsr.references import EEPath
    from ffsr.sim import Simulator

    s = setup.with_settings(setup.settings.replace(backend=backend))
    flush = np.zeros(8 << 20)
    rows = []
    for method in (m for m in LOOP_METHODS if m in s.specs):
        c = s.build(method, plant)
        timed_episode(s.nominal, plant, case, c, 300)
        plant_sim = Simulator.of(s.nominal, plant)
        plant_sim.reset(case.theta0)
        m = plant_sim.measure().robot(0)         # copies: the plant's steps below leave it case 1's start
        ref = EEPath.from_case(case)
        ref.reset(m)
        r = ref.sample(m)
        tau = np.zeros((1, 6))
        plant_s = float(np.median([_seconds(lambda: plant_sim.step(tau)) for _ in range(20)]))

        def spin(until):
            while time.perf_counter() < until:
                pass
        before = {"back to back": lambda: None, "after the plant's step": lambda: plant_sim.step(tau),
                  "after as long a spin": lambda: spin(time.perf_counter() + plant_s),
                  "after a 64 MiB rewrite": lambda: flush.__iadd__(1.0)}
        c.step(m, r)
        times = {k: [] for k in BETWEEN}
        for _ in range(blocks):
            for k in BETWEEN:
                before[k]()
                times[k].append(_seconds(lambda: c.step(m, r)))
        row = {"controller": method, "plant step_us": 1e6 * plant_s}
        for k in BETWEEN:
            row[f"{k}_us"] = 1e6 * float(np.median(times[k]))
        row["min back to back_us"] = 1e6 * min(times["back to back"])
        rows.append(row)
    return BenchResult(f"the {backend} step on one state of case {case.id}, after what runs between two steps "
                       f"[us; median of {blocks} interleaved blocks]", rows, "controller")


def _seconds(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


_FIRST_CALL = """
import time, numpy as np
t0 = time.perf_counter()
from ffsr import sim_compiled
from ffsr.control import compiled
compiled.warm()
sim_compiled.warm()
print(time.perf_counter() - t0)
"""


def compile_times() -> BenchResult:
    """The kernels' first call in a fresh process (the controllers' and the plant's integrator's): compiled (an empty
    numba cache), then loaded from the cache that run wrote (what every later process, a Monte Carlo worker too,
    pays)."""
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("compile (empty cache)", "load (cache written)"):
            out = subprocess.run([sys.executable, "-c", _FIRST_CALL], env=env, capture_output=True, text=True,
                                 cwd=Path(__file__).resolve().parents[2], check=True)
            rows.append({"first call": label, "seconds": float(out.stdout.split()[-1])})
    return BenchResult("the compiled kernels' first call in a fresh process (import included) [s]", rows, "first call")
