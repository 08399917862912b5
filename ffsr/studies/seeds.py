"""Training seeds (docs/seeds.md): the numbers the report counts over seeds. Seed 0 is the pipeline's own models;
every other seed k trained the same rows again (``models/<name>_seed<k>``) and reran the closed loop on them
(``out_dir/seeds/seed<k>/``). The sentences are ``ffsr.report.seeds``'s.

- :func:`spread` and :func:`case_over_seeds`: a number's seed-0 value, median and range over the seeds;
- :func:`claim_counts`: every claim of the report evaluated per seed, "holds in k of n";
- :func:`pooled_episodes`: the Monte Carlo episodes over (plant draw, training seed) pairs, draw for draw the same
  plants on every seed (common random numbers), numbered so that a pair's variants stay paired;
- :func:`knife_edge`: what decides whether DK-FOSMC's law settles on a seed's model, from the model and the plant.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

SETTLED = "settling_time"     # a case run settles where its error stays in the band before the end (finite)


def spread(values: dict[int, float]) -> dict:
    """Seed 0's value, then the median, mean, min and max over every seed that has one."""
    v = np.array([x for x in values.values() if x is not None and np.isfinite(x)], float)
    return {"seed0": values.get(0, np.nan), "median": float(np.median(v)) if len(v) else np.nan,
            "mean": float(v.mean()) if len(v) else np.nan, "min": float(v.min()) if len(v) else np.nan,
            "max": float(v.max()) if len(v) else np.nan, "seeds": len(v)}


def learning_over_seeds(metrics: dict[int, dict[int, dict]], key: str, row: str) -> pd.DataFrame:
    """Per table row (``metrics[row value][seed]``: that model's metrics.json): ``key``'s spread over seeds."""
    return pd.DataFrame([{row: r, **spread({k: m[key] for k, m in per_seed.items()})}
                         for r, per_seed in metrics.items()])


def case_over_seeds(tables: dict[int, pd.DataFrame], metrics=("rmse", "itse", "isci")) -> pd.DataFrame:
    """Per controller of a case (``tables[seed]``: that seed's control/case<n>/metrics.csv): RMSE, ITSE and ISCI at
    seed 0 and their median and range over seeds, and in how many seeds the run settled (never failed, and its
    error stayed in the band before the end)."""
    rows = []
    for method in tables[0].method:
        per = {k: t.set_index("method").loc[method] for k, t in tables.items() if method in set(t.method)}
        row = {"method": method, "seeds": len(per)}
        for m in metrics:
            s = spread({k: (np.nan if r["failed"] else float(r[m])) for k, r in per.items()})
            row |= {f"{m}_seed0": s["seed0"], f"{m}_median": s["median"], f"{m}_min": s["min"], f"{m}_max": s["max"]}
        row["settled"] = sum(bool(not r["failed"] and np.isfinite(float(r[SETTLED]))) for r in per.values())
        row["settled_seeds"] = " ".join(str(k) for k, r in per.items()
                                        if not r["failed"] and np.isfinite(float(r[SETTLED])))
        rows.append(row)
    return pd.DataFrame(rows)


def claim_counts(per_seed: dict[int, dict[str, dict]]) -> pd.DataFrame:
    """Every claim (``per_seed[seed]``: that seed's claims.json, name -> {text, holds, ...}) with seed 0's verdict,
    in how many of the seeds that evaluated it it holds, and its status: a finding only where it holds in every
    seed that evaluated it (the rule, chosen before the seeds were run: all of them)."""
    names = list(dict.fromkeys(n for claims in per_seed.values() for n in claims))
    rows = []
    for n in names:
        verdicts = {k: c[n]["holds"] for k, c in per_seed.items() if n in c and c[n]["holds"] is not None}
        text = next(c[n]["text"] for c in per_seed.values() if n in c)
        k, total = sum(bool(v) for v in verdicts.values()), len(verdicts)
        seed0 = verdicts.get(0)
        status = ("not tested" if not total else "seed 0 only" if total == 1 else
                  "finding" if k == total else "fails in every seed" if k == 0 else "depends on the seed")
        rows.append({"claim": n, "text": text, "seed0": seed0, "holds": k, "evaluated": total, "status": status,
                     "changes": bool(total > 1 and seed0 is not None and (seed0 and k < total or not seed0 and k > 0)),
                     "seeds_holding": " ".join(str(s) for s, v in verdicts.items() if v)})
    return pd.DataFrame(rows, columns=["claim", "text", "seed0", "holds", "evaluated", "status", "changes",
                                       "seeds_holding"])


def pooled_episodes(frames: dict[int, pd.DataFrame]) -> tuple[pd.DataFrame, int]:
    """The Monte Carlo episodes of every seed (``frames[seed]``: its episodes.parquet) on the draws all seeds ran,
    as one study over (draw, seed) pairs: ``episode`` becomes draw * S + the seed's index, so each pair's
    variants stay paired, draws < n stay the first n * S episodes (the ablation subset), and ``train_seed`` and
    ``draw`` keep where a row came from. Returns the frame and the draws per seed."""
    seeds = sorted(frames)
    draws = min(int(f.episode.max()) + 1 for f in frames.values())
    parts = []
    for i, k in enumerate(seeds):
        f = frames[k][frames[k].episode < draws].copy()
        f.insert(0, "train_seed", k)
        f.insert(1, "draw", f.episode)
        f["episode"] = f.draw * len(seeds) + i
        parts.append(f)
    return pd.concat(parts, ignore_index=True).sort_values(["episode", "variant"], kind="stable"), draws


def knife_edge(A_lift: np.ndarray, B_lift: np.ndarray, C: np.ndarray, K: np.ndarray, kp: float, dt: float,
               H: np.ndarray, J: np.ndarray) -> dict:
    """DK-FOSMC's law u = (CB)^+ K e (eq. 31 without its fractional terms) on one seed's model (the lifted A, B, C)
    and the plant at a configuration (``H``: the free-floating joint inertia H*, ``J``: the generalized Jacobian
    J_g). The plant over one period with the torque held: theta+ = theta + dt omega + dt^2/2 H^-1 u, omega+ = omega +
    dt H^-1 u; the reference layer linearised at the target: e = [-k_p dt P dtheta; -k_p P dtheta - domega], P =
    J^+ J. Returns the model's CB against the plant's (the ratio of its position rows to its rate rows, dt/2 for
    the plant), sigma_min and the condition number of CB, the gain's norm, and the largest |eigenvalue| of the
    closed loop on the plant other than the self-motion modes (eigenvalue 1: the arm's null space, which the
    law leaves alone)."""
    CB = C @ B_lift
    gain = np.linalg.pinv(CB) @ np.diag(K)
    n = H.shape[0]
    Hinv = np.linalg.inv(H)
    plant_cb = np.vstack([0.5 * dt ** 2 * Hinv, dt * Hinv])
    P = np.linalg.pinv(J) @ J
    E = np.block([[-kp * dt * P, np.zeros((n, n))], [-kp * P, -np.eye(n)]])
    Phi = np.block([[np.eye(n), dt * np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    loop = Phi + plant_cb @ gain @ E
    lam = np.linalg.eigvals(loop)
    moving = lam[np.abs(lam - 1.0) > 1e-9]
    sv = np.linalg.svd(CB, compute_uv=False)
    return {"cb_position_to_rate": float(np.linalg.norm(CB[:n]) / np.linalg.norm(CB[n:])),
            "plant_position_to_rate": 0.5 * dt,
            "cb_rate_to_plant": float(np.linalg.norm(CB[n:]) / np.linalg.norm(plant_cb[n:])),
            "cb_sigma_min": float(sv[-1]), "cb_condition": float(sv[0] / sv[-1]),
            "gain_norm": float(np.linalg.norm(gain, 2)),
            "rho_loop": float(np.abs(moving).max()) if len(moving) else float("nan"),
            "rho_model": float(np.abs(np.linalg.eigvals(A_lift)).max())}
