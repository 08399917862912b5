"""The paper's figures as PNG files (matplotlib, headless)."""
from __future__ import annotations

import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def den_prediction(path: Path, t: np.ndarray, p_next: np.ndarray, p_pred: np.ndarray,
                   p_floor: np.ndarray, title: str) -> None:
    """Fig. 7 analogue: true p_e(k+1) and its one-step DEN prediction, with errors of DEN and J_g."""
    fig, ax = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for i, c in enumerate("xyz"):
        ax[i].plot(t, p_next[:, i], "k", lw=1.5, label="simulator")
        ax[i].plot(t, p_pred[:, i], "--", color="tab:orange", lw=1.2, label="DEN one-step")
        ax[i].set_ylabel(f"$p_{c}$ [m]")
    ax[3].semilogy(t, np.linalg.norm(p_pred - p_next, axis=1), color="tab:orange", lw=0.8, label="DEN")
    ax[3].semilogy(t, np.linalg.norm(p_floor - p_next, axis=1), color="tab:blue", lw=0.8,
                   label="analytic $J_g$ (floor)")
    ax[3].set_ylabel("|error| [m]")
    ax[3].set_xlabel("t [s]")
    ax[0].legend(loc="upper right")
    ax[3].legend(loc="upper right")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def dkn_rollout(path: Path, t: np.ndarray, x_true: np.ndarray, x_ahead: np.ndarray, x_open: np.ndarray,
                steps: int, title: str) -> None:
    """Fig. 8 analogue: theta and dtheta, truth vs steps-ahead predictions vs one open-loop rollout."""
    fig, ax = plt.subplots(6, 2, figsize=(11, 11), sharex=True)
    for j in range(6):
        for col, (off, unit) in enumerate(((0, "rad"), (6, "rad/s"))):
            a = ax[j, col]
            a.plot(t, x_true[:, off + j], "k", lw=1.5, label="simulator")
            a.plot(t, x_ahead[:, off + j], "--", color="tab:orange", lw=1.2, label=f"{steps}-step-ahead")
            a.plot(t, x_open[:, off + j], ":", color="tab:blue", lw=1.2, label="open-loop rollout")
            a.set_ylabel(("$\\theta_%d$" if col == 0 else "$\\dot\\theta_%d$") % (j + 1) + f" [{unit}]")
    ax[0, 0].legend(loc="upper right", fontsize=7)
    ax[-1, 0].set_xlabel("t [s]")
    ax[-1, 1].set_xlabel("t [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def ablation(path: Path, x: list[int], ours: list[float], paper: list[float], xlabel: str,
             ylabel: str, title: str) -> None:
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(x, ours, "o-", label="ffsr (this run)")
    ax.plot(x, paper, "s--", label="paper")
    ax.set_yscale("log")
    ax.set_xticks(x)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def seed_points(path: Path, panels: dict[str, dict[str, dict[int, float]]], ylabel: str, title: str) -> None:
    """One panel per key of ``panels`` (e.g. a metric), one column per group (a controller, a table row), one point
    per training seed (seed 0 filled, the others open): the spread a single run hides."""
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.6), squeeze=False)
    for ax, (name, groups) in zip(axes[0], panels.items()):
        for i, (group, per_seed) in enumerate(groups.items()):
            seeds = sorted(per_seed)
            y = np.array([per_seed[k] for k in seeds], float)
            x = i + np.linspace(-0.15, 0.15, len(seeds)) if len(seeds) > 1 else np.array([float(i)])
            ax.scatter(x[1:], y[1:], facecolors="none", edgecolors="C0", zorder=3,
                       label="the other seeds" if i == 0 and len(seeds) > 1 else None)
            ax.scatter(x[:1], y[:1], color="C3", zorder=4, label="seed 0" if i == 0 else None)
        ax.set_xticks(range(len(groups)))
        ax.set_xticklabels(list(groups), rotation=20, ha="right", fontsize=8)
        ax.set_yscale("log")
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(ylabel)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    _save(fig, path)


# -- closed loop (Figs. 9-17) -------------------------------------------------------------------

def _err(res) -> np.ndarray:
    return np.linalg.norm(res.ee[:, 0] - res.p_ref[:, 0], axis=1)


def _save(fig, path: Path, dpi: int = 110) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def case_trajectories(path: Path, runs: dict, title: str) -> None:
    """Figs. 9 / 15: EE paths of every controller and the reference, in 3-D [m]."""
    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    ref = next(iter(runs.values())).p_ref[:, 0]
    ax.plot(*ref.T, "k--", lw=1.5, label="reference")
    ax.scatter(*ref[0], color="k", s=20)
    for label, res in runs.items():
        ax.plot(*res.ee[:, 0].T, lw=1.2, label=label)
    ax.scatter(*next(iter(runs.values())).ee[0, 0], color="tab:red", s=25, label="start")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left")
    _save(fig, path)


def case_errors(path: Path, runs: dict, title: str) -> None:
    """Figs. 10 / 16: ||p_ref - p_e|| against time, linear and log scale."""
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for label, res in runs.items():
        for a in ax:
            a.plot(res.t, _err(res), lw=1.1, label=label)
    ax[0].set_ylabel("||error|| [m]")
    ax[1].set_yscale("log")
    ax[1].set_ylabel("||error|| [m] (log)")
    ax[1].axhline(0.01, color="grey", lw=0.8, ls=":")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(fontsize=8)
    ax[0].set_title(title)
    _save(fig, path)


def case_torques(path: Path, runs: dict, limit: float, title: str) -> None:
    """Figs. 11 / 17: applied joint torques of each controller [N m]."""
    fig, ax = plt.subplots(len(runs), 1, figsize=(8, 2.2 * len(runs)), sharex=True, squeeze=False)
    for a, (label, res) in zip(ax[:, 0], runs.items()):
        for j in range(6):
            a.plot(res.t, res.u[:, 0, j], lw=0.9, label=f"u{j + 1}")
        a.axhline(limit, color="grey", lw=0.6, ls=":")
        a.axhline(-limit, color="grey", lw=0.6, ls=":")
        a.set_ylabel("u [N m]")
        a.set_title(label, fontsize=9)
    ax[0, 0].legend(fontsize=7, ncol=6, loc="upper right")
    ax[-1, 0].set_xlabel("t [s]")
    fig.suptitle(title)
    _save(fig, path)


def case_base_attitude(path: Path, runs: dict, title: str) -> None:
    """Fig. 12: base attitude change from the start [deg] and the integrated disturbance sum ||omega_0||^2."""
    fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for label, res in runs.items():
        w = np.clip(np.abs(res.base_quat[:, 0, 3]), 0.0, 1.0)
        ax[0].plot(res.t, np.degrees(2 * np.arccos(w)), lw=1.1, label=label)
        ax[1].plot(res.t, np.cumsum(np.sum(res.base_omega[:, 0] ** 2, axis=1)), lw=1.1, label=label)
    ax[0].set_ylabel("base rotation [deg]")
    ax[1].set_ylabel("sum ||omega_0||^2 [rad^2/s^2]")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(fontsize=8)
    ax[0].set_title(title)
    _save(fig, path)


def tfo_vs_dk_mpc(path: Path, tfo, dk, title: str) -> None:
    """Fig. 13: the same MPC on the TFO variable s and on the error e."""
    fig, ax = plt.subplots(figsize=(7, 3.8))
    ax.semilogy(tfo.t, _err(tfo), lw=1.3, label="TFO-MPC (cost on s)")
    ax.semilogy(dk.t, _err(dk), lw=1.3, label="DK-MPC (cost on e)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||error|| [m]")
    ax.set_title(title)
    ax.legend()
    _save(fig, path)


def solve_times(path: Path, runs: dict, title: str) -> None:
    """Fig. 14: per-step controller time [ms] (DEN, lift, linear term and QP for the MPCs)."""
    fig, ax = plt.subplots(figsize=(8, 3.8))
    for label, res in runs.items():
        ax.plot(res.t, 1e3 * res.controller_time, lw=0.7, label=f"{label} (mean {1e3 * res.controller_time.mean():.2f} ms)")
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("controller step [ms]")
    ax.set_title(title)
    ax.legend(fontsize=8)
    _save(fig, path)


# -- Monte Carlo study ----------------------------------------------------------------------------

def mc_distributions(path: Path, frame, variants: list[str], labels: dict, metrics: list[tuple[str, str]],
                     title: str) -> None:
    """One box plot per metric (log scale), a horizontal box per variant, the variants named once at the left (long
    labels wrapped) and the figure as tall as they need; failed runs left out (their count in the label)."""
    names = []
    for v in variants:
        failed = int(frame[frame.variant == v].failed.sum())
        names.append(textwrap.fill(labels.get(v, v), 48) + (f" ({failed} failed)" if failed else ""))
    rows = sum(n.count("\n") + 1 for n in names)
    fig, ax = plt.subplots(1, len(metrics), figsize=(3.3 * len(metrics) + 3.0, max(2.8, 1.4 + 0.22 * rows + 0.1 * len(names))),
                           squeeze=False, sharey=True)
    for a, (m, unit) in zip(ax[0], metrics):
        data = []
        for v in variants:
            g = frame[(frame.variant == v)]
            ok = g.loc[~g.failed, m].to_numpy(float)
            data.append(ok[np.isfinite(ok) & (ok > 0)])
        a.boxplot(data, whis=(5, 95), showmeans=True, flierprops={"markersize": 3}, orientation="horizontal")
        a.set_xscale("log")
        a.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())   # a narrow decade: no crowded minor labels
        a.set_title(f"{m} [{unit}]" if unit else m, fontsize=9)
    ax[0, 0].set_yticks(range(1, len(names) + 1), names, fontsize=7)
    ax[0, 0].invert_yaxis()                 # the first variant on top
    fig.suptitle(title, fontsize=10)
    _save(fig, path)


def mc_success(path: Path, frame, variants: list[str], labels: dict, draws: list[tuple[str, str]],
               bins: int = 5) -> None:
    """Success rate against each draw (quantile bins), a line per variant."""
    fig, ax = plt.subplots(1, len(draws), figsize=(4.2 * len(draws), 3.6), squeeze=False)
    for a, (col, label) in zip(ax[0], draws):
        x = frame[col].to_numpy(float)
        edges = np.unique(np.quantile(x, np.linspace(0, 1, bins + 1)))
        for v in variants:
            g = frame[frame.variant == v]
            idx = np.clip(np.searchsorted(edges, g[col].to_numpy(float), side="right") - 1, 0, len(edges) - 2)
            rate = [g.success.to_numpy()[idx == i].mean() if np.any(idx == i) else np.nan for i in range(len(edges) - 1)]
            a.plot(0.5 * (edges[1:] + edges[:-1]), rate, "o-", label=labels.get(v, v))
        a.set_xlabel(label)
        a.set_ylabel("success rate")
        a.set_ylim(-0.05, 1.05)
    ax[0, 0].legend(fontsize=7)
    fig.suptitle("Success (mean error over the last window below tolerance) against the draw", fontsize=10)
    _save(fig, path)


def success_vs_threshold(path: Path, curve, variants: list[str], labels: dict, tolerance_cm: float) -> None:
    """Success rate against the success threshold [cm], a line per variant (the mean over training seeds) with the
    seeds' range shaded. ``curve``: rows (train_seed, variant, threshold_cm, success)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for v in variants:
        g = curve[curve.variant == v].groupby("threshold_cm").success
        if not len(g):
            continue
        line, = ax.plot(g.mean().index, g.mean().to_numpy(), "o-", ms=3, lw=1.4, label=labels.get(v, v))
        ax.fill_between(g.mean().index, g.min().to_numpy(), g.max().to_numpy(), color=line.get_color(), alpha=0.15,
                        lw=0)
    ax.axvline(tolerance_cm, color="grey", lw=0.8, ls=":", label=f"the study's threshold ({tolerance_cm:g} cm)")
    ax.set_xlabel("success threshold on the final mean EE error [cm]")
    ax.set_ylabel("success rate (mean over seeds; range shaded)")
    ax.set_ylim(-0.03, 1.03)
    ax.legend(fontsize=7, loc="lower right")
    ax.set_title("Monte Carlo success against where its line is drawn", fontsize=10)
    _save(fig, path)


def scale_ray(path: Path, ray, targets: dict) -> None:
    """ITSE over N(s) steps against the start s along the ray, a panel per case, the paper's ITSE as a line and the
    start found marked. ``ray``: rows (case, s, itse, outcome); ``targets``: case<n> -> (paper ITSE, s found)."""
    cases = sorted(ray.case.unique()) if len(ray) else []
    fig, ax = plt.subplots(1, max(1, len(cases)), figsize=(4.6 * max(1, len(cases)), 3.6), squeeze=False)
    for a, c in zip(ax[0], cases):
        g = ray[ray.case == c].sort_values("s")
        ok = g.outcome.isin(["success", "offset"]) & (g.steps > 0)
        a.semilogy(g.s[ok], g.itse[ok], "o-", ms=4, label="ITSE over N(s) (usable start)")
        if (~ok).any():   # no ITSE over N(s): marked along the bottom of the panel, with the outcome
            a.plot(g.s[~ok], np.full((~ok).sum(), 0.04), "x", color="C3", transform=a.get_xaxis_transform(),
                   label="start that goes bad or never reaches the paper's RMSE")
            for r in g[~ok].itertuples():
                a.annotate(r.outcome, (r.s, 0.08), xycoords=("data", "axes fraction"), fontsize=6, ha="center",
                           color="C3")
        itse, found = targets.get(f"case{c}", (np.nan, None))
        a.axhline(itse, color="grey", ls=":", lw=0.9, label=f"the paper's ITSE ({itse:g})")
        if found is not None:
            a.axvline(found, color="C2", lw=0.9, label=f"s found ({found:.3f})")
        a.set_xlabel("start along the ray, s (1 = our case)")
        a.set_title(f"case {c}", fontsize=9)
    ax[0, 0].set_ylabel("ITSE")
    ax[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle("Where the paper's case starts: the start whose ITSE, over the steps that give the paper's RMSE, "
                 "is the paper's", fontsize=9)
    _save(fig, path)


# -- learned models ------------------------------------------------------------------------------

def horizon_curves(path: Path, steps: np.ndarray, curves: dict, title: str) -> None:
    """Open-loop prediction RMSE of x at each predicted step, one line per model (log scale)."""
    fig, ax = plt.subplots(figsize=(8, 4.8))
    for label, c in curves.items():
        ax.plot(steps, c, lw=1.2, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("predicted step [10 ms]")
    ax.set_ylabel("RMSE of x at that step (rad, rad/s)")
    ax.axvline(10, color="grey", lw=0.7, ls=":")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=6.5, ncol=2)
    _save(fig, path)


# -- robustness map and capture ---------------------------------------------------------------------

AXIS_LABELS = {"spread": "per-body uncertainty half-width", "heavier": "heavier plant (every body x)",
               "disturbance": "disturbance amplitude (x the paper's)", "distance": "targets against the data's box"}


def sweep_success(path: Path, sweep, methods: list[str], labels: dict, level: float) -> None:
    """Success rate with its Wilson interval against each axis of the one-axis sweeps, a line per controller.
    ``sweep``: rows (axis, value, method, success_rate, success_ci_low, success_ci_high)."""
    axes = list(dict.fromkeys(sweep.axis))
    fig, ax = plt.subplots(1, len(axes), figsize=(4.2 * len(axes), 3.8), squeeze=False)
    for a, axis in zip(ax[0], axes):
        part = sweep[sweep.axis == axis]
        ticks = list(dict.fromkeys(part.value))
        x = np.arange(len(ticks))
        for j, m in enumerate(methods):
            g = part[part.method == m].set_index("value").reindex(ticks)
            shift = (j - (len(methods) - 1) / 2) * 0.06
            a.errorbar(x + shift, g.success_rate, yerr=[g.success_rate - g.success_ci_low,
                                                        g.success_ci_high - g.success_rate],
                       fmt="o-", ms=4, capsize=2, lw=1.2, label=labels.get(m, m))
        a.axhline(level, color="grey", lw=0.7, ls=":")
        a.set_xticks(x, [str(t) for t in ticks])
        a.set_xlabel(AXIS_LABELS.get(axis, axis))
        a.set_ylim(-0.05, 1.05)
    ax[0, 0].set_ylabel("success rate (Wilson interval)")
    ax[0, 0].legend(fontsize=7)
    fig.suptitle("Where each controller stops succeeding: one axis at a time, the others at the nominal cell",
                 fontsize=10)
    _save(fig, path)


def success_heatmap(path: Path, grid: dict, rows: list, cols: list, row_label: str, col_label: str,
                    labels: dict) -> None:
    """Success rate over two axes, one panel per controller; ``grid[method]`` is (len(rows), len(cols))."""
    methods = list(grid)
    fig, ax = plt.subplots(1, len(methods), figsize=(3.6 * len(methods), 3.4), squeeze=False)
    for a, m in zip(ax[0], methods):
        im = a.imshow(grid[m], vmin=0, vmax=1, cmap="RdYlGn", origin="lower", aspect="auto")
        for i in range(len(rows)):
            for j in range(len(cols)):
                if np.isfinite(grid[m][i, j]):
                    a.text(j, i, f"{grid[m][i, j]:.0%}", ha="center", va="center", fontsize=7)
        a.set_xticks(range(len(cols)), [str(c) for c in cols])
        a.set_yticks(range(len(rows)), [str(r) for r in rows])
        a.set_xlabel(col_label, fontsize=8)
        a.set_title(labels.get(m, m), fontsize=9)
    ax[0, 0].set_ylabel(row_label, fontsize=8)
    fig.colorbar(im, ax=ax[0].tolist(), shrink=0.8, label="success rate")
    fig.suptitle("Success over two axes (the others at the nominal cell)", fontsize=10)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def psi_error_by_distance(path: Path, table, title: str) -> None:
    """The DEN's Psi error (mean and bootstrap interval) per target placement: against the plant's J_g and
    the nominal robot's. ``table``: rows (distance, which, mean, ci_low, ci_high)."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    places = list(dict.fromkeys(table.distance))
    for j, which in enumerate(dict.fromkeys(table.which)):
        g = table[table.which == which].set_index("distance").reindex(places)
        x = np.arange(len(places)) + (j - 0.5) * 0.1
        ax.errorbar(x, g["mean"], yerr=[g["mean"] - g.ci_low, g.ci_high - g["mean"]], fmt="o-", capsize=3,
                    label=which)
    ax.set_xticks(range(len(places)), places)
    ax.set_ylabel("||Psi - J_g||_F / ||J_g||_F along the run")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    _save(fig, path)


def capture_recovery(path: Path, summary, labels: dict, band: float) -> None:
    """Median recovery time (bootstrap interval) and the recovered share against the payload mass."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    for m in dict.fromkeys(summary.method):
        g = summary[summary.method == m].sort_values("mass")
        med = g.recovery_time_median.to_numpy(float)
        lo, hi = g.recovery_time_ci_low.to_numpy(float), g.recovery_time_ci_high.to_numpy(float)
        finite = np.isfinite(med)
        ax[0].errorbar(g.mass[finite], med[finite], yerr=[med[finite] - lo[finite],
                                                          np.where(np.isfinite(hi), hi, med)[finite] - med[finite]],
                       fmt="o-", capsize=3, label=labels.get(m, m))
        ax[1].plot(g.mass, g.recovered_rate, "o-", label=labels.get(m, m))
    ax[0].set_xscale("log")
    ax[1].set_xscale("log")
    ax[0].set_xlabel("payload [kg]")
    ax[1].set_xlabel("payload [kg]")
    ax[0].set_ylabel(f"recovery to {band * 100:g} cm after the grasp [s]")
    ax[1].set_ylabel("recovered share")
    ax[1].set_ylim(-0.05, 1.05)
    ax[0].legend(fontsize=7)
    fig.suptitle("Capture: recovery after grasping a payload at rest (median over the episodes)", fontsize=10)
    _save(fig, path)


def capture_errors(path: Path, series: dict, labels: dict, t_grasp: float, band: float) -> None:
    """The recorded episode's EE error per controller, one panel per payload mass."""
    masses = sorted({mass for _, mass in series})
    fig, ax = plt.subplots(1, len(masses), figsize=(4.2 * len(masses), 3.6), squeeze=False, sharey=True)
    for a, mass in zip(ax[0], masses):
        for (method, m), (t, e) in series.items():
            if m == mass:
                a.semilogy(t, np.maximum(e, 1e-5), lw=1.0, label=labels.get(method, method))
        a.axvline(t_grasp, color="grey", lw=0.7, ls=":")
        a.axhline(band, color="grey", lw=0.7, ls="--")
        a.set_title(f"{mass:g} kg", fontsize=9)
        a.set_xlabel("t [s]")
    ax[0, 0].set_ylabel("EE error [m]")
    ax[0, 0].legend(fontsize=7)
    fig.suptitle("Capture: the recorded episode's EE error (grasp dotted, recovery band dashed)", fontsize=10)
    _save(fig, path)


def adaptation_summary(path: Path, table, labels: dict) -> None:
    """Fixed against adaptive: the capture's mean recovery time per payload mass, and the map cells' mean RMSE,
    per controller (the paired changes are in adaptation/paired.csv)."""
    panels = [("capture", "recovery_time", "mean recovery after the grasp [s]", "payload [kg]"),
              ("map", "rmse", "mean RMSE [m]", "")]
    panels = [p for p in panels if not table[(table.scenario == p[0]) & (table.metric == p[1])].empty]
    fig, ax = plt.subplots(1, max(len(panels), 1), figsize=(6 * max(len(panels), 1), 4.2), squeeze=False)
    for a, (scenario, metric, ylabel, xlabel) in zip(ax[0], panels):
        t = table[(table.scenario == scenario) & (table.metric == metric)]
        conds = list(dict.fromkeys(t.condition.astype(str)))
        methods = list(dict.fromkeys(t.method))
        width = 0.8 / (2 * len(methods))
        for j, m in enumerate(methods):
            g = t[t.method == m].set_index(t[t.method == m].condition.astype(str)).reindex(conds)
            x = np.arange(len(conds))
            for k, (arm, hatch) in enumerate((("fixed", ""), ("adaptive", "//"))):
                a.bar(x + (2 * j + k - len(methods) + 0.5) * width, g[f"{arm}_mean"], width, color=f"C{j}",
                      hatch=hatch, edgecolor="k", linewidth=0.4, label=f"{labels.get(m, m)}, {arm}")
        a.set_xticks(np.arange(len(conds)))
        a.set_xticklabels([c.replace(",", "\n") for c in conds], fontsize=7)
        a.set_ylabel(ylabel)
        a.set_xlabel(xlabel)
        a.legend(fontsize=7)
    fig.suptitle("Online self-learning: fixed (plain) against adaptive (hatched), the same draws", fontsize=10)
    _save(fig, path)


def tuning_curve(path: Path, table, label: str) -> None:
    """A tuning study's objective per trial (failed trials marked at the bottom) and its running best, the paper's gains
    (trial 0) as a line. ``table``: ``ffsr.tuning.study.trials_table``."""
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    ok = table.state == "complete"
    ax.semilogy(table.trial[ok] + 1, table.objective[ok], "o", ms=3.5, color="C0", alpha=0.6, label="trial")
    ax.semilogy(table.trial + 1, table.best_so_far, "-", color="C1", lw=1.6, label="best so far")
    if (~ok).any():
        ax.plot(table.trial[~ok] + 1, np.full((~ok).sum(), 0.03), "x", color="C3", transform=ax.get_xaxis_transform(),
                label="failed")
    if ok.iloc[0] if len(table) else False:
        ax.axhline(table.objective.iloc[0], color="grey", ls=":", lw=1, label="the paper's gains (trial 1)")
    ax.set_xlabel("trial")
    ax.set_ylabel("mean cost over the tuning draws")
    ax.legend(fontsize=7)
    ax.set_title(f"Tuning {label}", fontsize=10)
    _save(fig, path)


def tuning_importance(path: Path, importance: dict, label: str) -> None:
    """Optuna's PED-ANOVA importance per parameter, as horizontal bars."""
    fig, ax = plt.subplots(figsize=(5.2, 0.45 * max(2, len(importance)) + 1.0))
    if not importance:
        ax.text(0.5, 0.5, "too few finished trials for importances", ha="center", va="center", transform=ax.transAxes)
    names = list(importance)[::-1]
    ax.barh(names, [importance[n] for n in names], color="C0")
    ax.set_xlim(0, 1)
    ax.set_xlabel("importance (PED-ANOVA, normalised)")
    ax.set_title(f"What decides {label}'s objective", fontsize=10)
    _save(fig, path)
