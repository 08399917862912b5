"""The report over training seeds (docs/seeds.md): Tables 3-6 with their spread, every claim as "holds in k of S",
the Monte Carlo study over (draw, seed) pairs, why DK-FOSMC settles on one seed's model and not another's, the
model ablation, the map's nominal and heaviest cells and the capture over seeds. Seed 0's numbers and sentences
stay where they were; this adds the seeds beside them. The numbers are ``ffsr.studies.seeds``'s."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ffsr import artifacts, data, plots
from ffsr.report.claims import Block, Claim, Section
from ffsr.report.closed_loop import mc_claims
from ffsr.report.inputs import read_csv, read_json, read_parquet
from ffsr.report.tables import markdown, mc_markdown
from ffsr.studies import seeds as seed_study
from ffsr.study.stats import summarize

KEY, TITLE = "seeds", "Training seeds: how much each number and claim depends on the training run"


@dataclass
class OverSeeds:
    """The seeds' sections, their tables (tables/<name>.csv) and what draws their figures."""

    sections: list[Section]
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    plots: list[Callable[[Path], None]] = field(default_factory=list)

    def figures(self, d: Path) -> None:
        for draw in self.plots:
            draw(d)


def _producer(stage: str, k: int) -> str:
    return stage + (f" train.seed={k}" if k else "")


def _fmt(v: float) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{v:.3g}"


def over_seeds(out: Path, s, tr, claims0: dict, claims_of: Callable[[int], dict], robot=None) -> OverSeeds:
    """Everything the report says over the seeds ``tr.all`` (``claims0``: seed 0's claims; ``claims_of(k)``: another
    seed's). With one seed, a line saying so."""
    seeds = tr.all
    if len(seeds) == 1:
        return OverSeeds([Section(KEY, TITLE, ["One training seed (train.seeds = []): every number above is one "
                                               "training run; `train.seeds=[1,2]` counts more (docs/seeds.md)."])])
    res = OverSeeds([])
    lines: list[Block] = [
        f"S = {len(seeds)} training seeds ({', '.join(map(str, seeds))}); seed 0 is the pipeline's own models, every "
        "other seed trained the same rows again from its own initialisation and batch order, on the same data, and "
        "the closed-loop stages ran on its models (out_dir/seeds/seed<k>/). A claim is a **finding** only where it "
        "holds in every seed that tests it (the rule, fixed before the seeds ran); tables/claims_over_seeds.csv has "
        "every claim.", ""]
    lines += _learning(out, s, tr, res)
    lines += _cases(out, s, seeds, res)
    counts = seed_study.claim_counts({0: claims0, **{k: claims_of(k) for k in seeds[1:]}})
    res.tables["claims_over_seeds"] = counts
    lines += _claims(counts, len(seeds))
    res.sections.append(Section(KEY, TITLE, lines))
    res.sections.append(_monte_carlo(out, s, seeds, res))
    if 1 in s.cases:
        res.sections.append(_knife_edge(out, s, seeds, res, robot))
    res.sections.append(_map_and_capture(out, seeds, res))
    return res


def _learning(out: Path, s, tr, res: OverSeeds) -> list[Block]:
    rows_l = [l for l in s.den_layers if l in tr.den_layers]
    rows_d = [d for d in s.dkn_dims if d in tr.dkn_dims]
    def metric(name: str, stage: str, k: int, key: str) -> float:
        return artifacts.load_metrics(artifacts.model_dir(out, artifacts.seeded(name, k)) / "metrics.json", _producer(stage, k), (key,))[key]

    den = {l: {k: {"test_rmse_one_step": metric(artifacts.den_name(l), f"train_den den.hidden_layers={l}", k,
                                                "test_rmse_one_step")} for k in tr.all} for l in rows_l}
    dkn = {d: {k: {"test_rmse_multistep": metric(artifacts.dkn_name(d), f"train_dkn dkn.d={d}", k, "test_rmse_multistep")}
               for k in tr.all} for d in rows_d}
    t3 = seed_study.learning_over_seeds(den, "test_rmse_one_step", "l")
    t4 = seed_study.learning_over_seeds(dkn, "test_rmse_multistep", "d")
    if s.dkn_second:
        second = {d: {k: {"test_rmse_multistep": metric(f"dkn_d{d}_{s.dkn_second}",
                                                        f"train_dkn dkn={s.dkn_second} dkn.d={d}", k,
                                                        "test_rmse_multistep")} for k in tr.all} for d in rows_d}
        t4b = seed_study.learning_over_seeds(second, "test_rmse_multistep", "d")
        t4 = t4.merge(t4b, on="d", suffixes=("", f"_{s.dkn_second}"))
    res.tables |= {"table3_over_seeds": t3, "table4_over_seeds": t4}
    res.plots.append(lambda d: plots.seed_points(
        d / "learning_over_seeds.png",
        {"Table 3: DEN one-step RMSE [m]": {f"l={l}": {k: v["test_rmse_one_step"] for k, v in den[l].items()}
                                            for l in rows_l},
         "Table 4: DKN multi-step RMSE": {f"d={d}": {k: v["test_rmse_multistep"] for k, v in dkn[d].items()}
                                          for d in rows_d}}, "RMSE", "Tables 3-4, one point per training seed"))
    others = [l for l in s.den_layers if l not in rows_l], [d for d in s.dkn_dims if d not in rows_d]
    note = (f" The other rows (l = {others[0]}, d = {others[1]}) are seed 0's alone (train.den_layers, "
            "train.dkn_dims: docs/seeds.md has the command for the whole tables); the trends across rows, and their "
            "claims, are seed 0's.") if any(others) else ""
    return ["**Tables 3-4 over seeds** (tables/table3_over_seeds.csv, table4_over_seeds.csv): seed 0, median, mean, "
            f"[min, max].{note}", "", markdown(t3.round(12)), "", markdown(t4.round(12)), "",
            "![Tables 3-4 over seeds](tables/learning_over_seeds.png)", ""]


def _cases(out: Path, s, seeds, res: OverSeeds) -> list[Block]:
    lines: list[Block] = []
    panels = {}
    for c in s.cases:
        tables = {k: read_csv(artifacts.control_dir(artifacts.seed_root(out, k), c) / "metrics.csv", _producer(f"control_case{c}", k))
                  for k in seeds}
        t = seed_study.case_over_seeds(tables)
        res.tables[f"table{4 + c}_case{c}_over_seeds"] = t
        view = pd.DataFrame({"method": t.method,
                             **{m.upper(): [f"{_fmt(r[f'{m}_seed0'])}; {_fmt(r[f'{m}_median'])} "
                                            f"[{_fmt(r[f'{m}_min'])}, {_fmt(r[f'{m}_max'])}]" for _, r in t.iterrows()]
                                for m in ("rmse", "itse", "isci")},
                             "settles in": [f"{r.settled} of {r.seeds}" for r in t.itertuples()]})
        lines += [f"**Table {4 + c} (case {c}) over seeds**: seed 0; median [min, max] over the {len(seeds)} seeds; "
                  "how many seeds' runs settle (the error stays in the band before the end).", "", markdown(view), ""]
        unsettled = [r.method for r in t.itertuples() if 0 < r.settled < r.seeds or (r.settled == 0 and r.seeds > 1)]
        if unsettled:
            lines.append(f"- Case {c}: " + "; ".join(
                f"{r.method} settles in {r.settled} of {r.seeds} seeds ({r.settled_seeds or 'none'}), RMSE "
                f"{_fmt(r.rmse_min)} to {_fmt(r.rmse_max)} m" for r in t.itertuples() if r.method in unsettled) + ".")
            lines.append("")
        panels[f"case {c}: RMSE [m]"] = {m: {k: float(tables[k].set_index("method").loc[m, "rmse"])
                                            for k in seeds if m in set(tables[k].method)} for m in t.method}
    res.plots.append(lambda d: plots.seed_points(d / "cases_over_seeds.png", panels, "RMSE [m]",
                                                 "Tables 5-6, one point per training seed"))
    return lines + ["![Tables 5-6 over seeds](tables/cases_over_seeds.png)", ""]


def _claims(counts: pd.DataFrame, n_seeds: int) -> list[Block]:
    tested = counts[counts.evaluated > 1]
    by = tested.status.value_counts()
    lines: list[Block] = [
        f"**Every claim over seeds**: of {len(counts)} claims, {len(tested)} are tested on more than one seed: "
        f"{by.get('finding', 0)} hold in every seed (findings), {by.get('depends on the seed', 0)} depend on the "
        f"seed, {by.get('fails in every seed', 0)} fail in every seed. The rest are seed 0's alone (they read an "
        "output only seed 0 has: the prediction horizons, the map, the capture, the adaptation study).", ""]
    changed = tested[tested.changes]
    if len(changed):
        lines += ["Claims that change status once the seeds are counted:", ""]
        lines += [f"- {r.text} ({r.claim.split('/')[0]}): seed 0 says {'holds' if r.seed0 else 'fails'}; holds in "
                  f"{r.holds} of {r.evaluated} (seeds {r.seeds_holding or 'none'})." for r in changed.itertuples()]
    else:
        lines.append("- No claim changes status once the seeds are counted.")
    t = tested.assign(seed0=tested.seed0.map({True: "holds", False: "fails"}),
                      k_of_S=[f"{r.holds} of {r.evaluated}" for r in tested.itertuples()])
    return lines + ["", markdown(t[["claim", "seed0", "k_of_S", "status"]]), ""]


def _monte_carlo(out: Path, s, seeds, res: OverSeeds) -> Section:
    frames, provs = {}, {}
    for k in seeds:
        d = artifacts.monte_carlo_dir(artifacts.seed_root(out, k))
        frames[k] = read_parquet(d / "episodes.parquet", _producer("monte_carlo", k))
        provs[k] = read_json(d / "provenance.json", _producer("monte_carlo", k))
    pooled, draws = seed_study.pooled_episodes(frames)
    mc = provs[0]["mc"]
    abl = min(int(p["mc"]["ablation"]["episodes"]) for p in provs.values())
    summary = summarize(pooled, mc["confidence"], mc["bootstrap_resamples"], int(provs[0]["seed"]), mc["reference"],
                        min(abl, draws) * len(seeds))
    from ffsr.report.tables import table_mc
    controllers = provs[0]["controllers"]
    table = table_mc(summary, {"fixed": s.paper_table5, "circle": s.paper_table6}, controllers)
    res.tables |= {"table_mc_over_seeds": table, "monte_carlo_summary_over_seeds": summary}
    lines: list[Block] = [
        f"The Monte Carlo study over (plant draw, training seed) pairs: draws 0-{draws - 1} on each of the "
        f"{len(seeds)} seeds' models, the same plants, starts and targets on every seed (common random numbers), "
        f"{draws * len(seeds)} pairs per controller; a success rate counts both sources of randomness, and the "
        "paired tests pair each (draw, seed) (tables/monte_carlo_summary_over_seeds.csv).", "",
        mc_markdown(table, controllers), "",
        *mc_claims(summary, float(mc["confidence"]), controllers, mc["reference"], s.significance), ""]
    lines += _ablation(frames, provs, seeds, res)
    return Section("monte_carlo_seeds", "Monte Carlo study over training seeds", lines)


def _ablation(frames, provs, seeds, res: OverSeeds) -> list[Block]:
    """Per ablation controller and model, the RMSE change against no lifting (``linear``) on each seed."""
    rows = []
    for k in seeds:
        p = provs[k]["mc"]
        n = int(p["ablation"]["episodes"])
        f = frames[k][(frames[k].episode < n) & ~frames[k].failed]
        mean = f.groupby("variant").rmse.mean()
        main_model = provs[k]["controller"]["model"]
        for c in p["ablation"]["controllers"]:
            ref = mean.get(f"{c}@linear")
            for m in [main_model, *p["ablation"]["models"]]:
                v = mean.get(c if m == main_model else f"{c}@{m}")
                if m != "linear" and ref is not None and v is not None:
                    rows.append({"controller": c, "model": m, "seed": k, "rmse": v, "rmse_linear": ref,
                                 "change_vs_linear": v / ref - 1.0})
    if not rows:
        return ["No model ablation with the no-lifting model on every seed: nothing to compare."]
    t = pd.DataFrame(rows)
    res.tables["ablation_over_seeds"] = t
    lines: list[Block] = ["**The closed-loop model ablation over seeds**: each model's mean RMSE against no lifting, "
                          "same controller, same ablation episodes, per seed (tables/ablation_over_seeds.csv):", ""]
    for (c, m), g in t.groupby(["controller", "model"], sort=False):
        ch = g.set_index("seed").change_vs_linear
        better = int((ch < 0).sum())
        lines.append(f"- {c} on {m}: {100 * ch.get(0, np.nan):+.1f} % at seed 0, median {100 * ch.median():+.1f} % "
                     f"[{100 * ch.min():+.1f}, {100 * ch.max():+.1f}] over {len(ch)} seeds; lower than no lifting in "
                     f"{better} of {len(ch)}.")
    return lines + [""]


def _knife_edge(out: Path, s, seeds, res: OverSeeds, robot) -> Section:
    """DK-FOSMC's law on each seed's DKN against the plant at the case-1 target (docs/seeds.md)."""
    from ffsr.learn.export import load_dkn
    from ffsr.robot import build_model, free_floating_inertia, generalized_jacobian, neutral, scaled

    case = artifacts.control_dir(out, 1)
    prov = read_json(case / "provenance.json", "control_case1")
    ctrl, sim = prov["controller"], prov["sim"]
    final = read_parquet(case / "timeseries_tfo_mpc.parquet", "control_case1")
    theta = final[data.THETA].to_numpy()[-1]
    if robot is None:
        return Section("knife_edge", "Why DK-FOSMC settles on one seed and not another", ["(no robot model given)"])
    heavier = scaled(robot, sim["mismatch"]["mass_scale"], sim["mismatch"]["inertia_scale"])
    model = build_model(heavier)
    robot_data = model.createData()
    q = neutral(model, theta)
    H, J = free_floating_inertia(model, robot_data, q), generalized_jacobian(model, robot_data, q)
    K = np.asarray(ctrl["K"], float)
    cases = {k: read_csv(artifacts.control_dir(artifacts.seed_root(out, k), 1) / "metrics.csv", _producer("control_case1", k))
             .set_index("method") for k in seeds}
    rows = []
    for k in seeds:
        m = load_dkn(out, int(ctrl["model"].split("_d")[1].split("_")[0]), artifacts.seeded(ctrl["model"], k),
                     _producer(f"train_dkn ({ctrl['model']})", k))
        r = cases[k].loc["dk_fosmc"] if "dk_fosmc" in cases[k].index else None
        rows.append({"seed": k, **seed_study.knife_edge(m.A, m.B, m.C, K, float(ctrl["kp"]), float(sim["dt"]), H, J),
                     "settles": bool(r is not None and not r["failed"] and np.isfinite(float(r["settling_time"]))),
                     "rmse_case1": float(r["rmse"]) if r is not None else np.nan,
                     "final_error_case1": float(r["final_error"]) if r is not None else np.nan})
    t = pd.DataFrame(rows)
    res.tables["knife_edge"] = t
    settles, not_ = t[t.settles], t[~t.settles]
    lines: list[Block] = [
        "DK-FOSMC's law is u = (CB)^+ [e + xi D[e(k)] - (I - K)(e + xi D[e(k-1)])] with the model's 12x6 CB; the "
        "plant's own CB is [dT^2/2 H*^-1; dT H*^-1] (its position rows dT/2 = "
        f"{0.5 * float(sim['dt']):g} of its rate rows). Per seed: the model's ratio of position to rate rows, its "
        "rate rows against the plant's, sigma_min and condition of CB, ||(CB)^+ K||, and the largest |eigenvalue| of "
        "the law without its fractional terms closed around the plant (20 % heavier, linearised at the case-1 "
        "target; the arm's self-motion, eigenvalue 1, left out); then whether case 1 settles (tables/knife_edge.csv).",
        "", markdown(t.round(6)), ""]
    if len(settles) and len(not_):
        split = [c for c in ("rho_loop", "cb_position_to_rate", "gain_norm", "cb_condition", "cb_rate_to_plant")
                 if settles[c].max() < not_[c].min() or settles[c].min() > not_[c].max()]
        lines.append(Claim("the seeds where DK-FOSMC settles are told apart by the linearised loop's largest "
                           "eigenvalue", "rho_loop" in split,
                           f"settling seeds {_span(settles.rho_loop)}, the others {_span(not_.rho_loop)}; "
                           f"separating columns: {', '.join(split) or 'none'}"))
    elif len(not_) == 0:
        lines.append(f"- DK-FOSMC settles in case 1 on all {len(t)} seeds; the linearised loop's largest |eigenvalue| "
                     f"spans {_span(t.rho_loop)}.")
    else:
        lines.append(f"- DK-FOSMC settles in case 1 on none of the {len(t)} seeds; the linearised loop's largest "
                     f"|eigenvalue| spans {_span(t.rho_loop)}.")
    return Section("knife_edge", "Why DK-FOSMC settles on one seed and not another", lines)


def _per_seed(frames: dict[int, pd.DataFrame], key: list[str], value: str) -> pd.DataFrame:
    """``value`` per seed (columns seed<k>) at every ``key`` point that every seed's frame has, sorted."""
    common = set.intersection(*(set(map(tuple, f[key].to_numpy())) for f in frames.values()))
    return pd.DataFrame([{**dict(zip(key, point)), **{f"seed{k}": float(f.set_index(key).loc[point, value])
                                                     for k, f in frames.items()}} for point in sorted(common)],
                        columns=[*key, *(f"seed{k}" for k in frames)])


def _span(x: pd.Series) -> str:
    return f"{x.min():.4g}" if x.min() == x.max() else f"{x.min():.4g}-{x.max():.4g}"


def _map_and_capture(out: Path, seeds, res: OverSeeds) -> Section:
    """The map's cells and the capture's masses that every seed ran, success and recovery per seed."""
    lines: list[Block] = []
    sweeps = {k: artifacts.robustness_dir(artifacts.seed_root(out, k)) / "cells.csv" for k in seeds}
    if all(p.is_file() for p in sweeps.values()):
        t = _per_seed({k: read_csv(p, _producer("robustness", k)) for k, p in sweeps.items()},
                      ["cell", "method"], "success_rate")
        res.tables["robustness_over_seeds"] = t
        lines += ["**The map's cells every seed ran** (success rate per seed; tables/robustness_over_seeds.csv):", "",
                  markdown(t), ""]
    else:
        lines.append("- The map ran on seed 0 alone (run `robustness train.seed=<k>` per seed: docs/seeds.md).")
    caps = {k: artifacts.capture_dir(artifacts.seed_root(out, k)) / "summary.csv" for k in seeds}
    if all(p.is_file() for p in caps.values()):
        t = _per_seed({k: read_csv(p, _producer("capture", k)) for k, p in caps.items()},
                      ["mass", "method"], "recovered_rate").rename(columns={"mass": "mass_kg"})
        res.tables["capture_over_seeds"] = t
        lines += ["**The capture over seeds** (share of episodes that recover, per seed; tables/capture_over_seeds.csv):",
                  "", markdown(t), ""]
    else:
        lines.append("- The capture ran on seed 0 alone (run `capture train.seed=<k>` per seed: docs/seeds.md).")
    return Section("map_capture_seeds", "The map and the capture over training seeds", lines)
