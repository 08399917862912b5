"""The report over training seeds (docs/seeds.md): Tables 3-6 with their spread, every claim as "holds in k of S",
the Monte Carlo study over (draw, seed) pairs with its two-stage intervals, the model ablation, the map's nominal
and heaviest cells and the capture over seeds (which network carries a seed's result is ``ffsr.report.model_swap``). Seed 0's numbers and sentences
stay where they were; this adds the seeds beside them. The numbers are ``ffsr.studies.seeds``'s."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ffsr import artifacts, plots
from ffsr.report import robust
from ffsr.report.claims import Block, Section
from ffsr.report.closed_loop import mc_claims
from ffsr.report.inputs import case_producer, read_csv, read_json, read_parquet
from ffsr.report.numbers import signed
from ffsr.report.tables import markdown, mc_markdown
from ffsr.studies import seeds as seed_study
from ffsr.study.inference import clopper_pearson
from ffsr.study.stats import Grids, relative, summarize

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


def over_seeds(out: Path, s, tr, claims0: dict, claims_of: Callable[[int], dict]) -> OverSeeds:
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
    runs = [(c, v) for c in s.cases for v in ("", *s.case_variants)
            if not v or all((artifacts.control_dir(artifacts.seed_root(out, k), c, v) / "metrics.csv").is_file()
                            for k in seeds)]
    for c, v in runs:
        name = artifacts.case_name(c, v)
        tables = {k: read_csv(artifacts.control_dir(artifacts.seed_root(out, k), c, v) / "metrics.csv",
                              case_producer(c, v, k)) for k in seeds}
        t = seed_study.case_over_seeds(tables)
        res.tables[f"table{4 + c}_{name}_over_seeds"] = t
        view = pd.DataFrame({"method": t.method,
                             **{m.upper(): [f"{_fmt(r[f'{m}_seed0'])}; {_fmt(r[f'{m}_median'])} "
                                            f"[{_fmt(r[f'{m}_min'])}, {_fmt(r[f'{m}_max'])}]" for _, r in t.iterrows()]
                                for m in ("rmse", "itse", "isci")},
                             "settles in": [f"{r.settled} of {r.seeds}" for r in t.itertuples()]})
        where = f"case {c}" + (f", {v.replace('_', ' ')}" if v else "")
        lines += [f"**Table {4 + c} ({where}) over seeds**: seed 0; median [min, max] over the {len(seeds)} seeds; "
                  "how many seeds' runs settle (the error stays in the band before the end).", "", markdown(view), ""]
        unsettled = [r.method for r in t.itertuples() if 0 < r.settled < r.seeds or (r.settled == 0 and r.seeds > 1)]
        if unsettled:
            lines += [f"- {where.capitalize()}, {r.method}: settles in {r.settled} of {r.seeds} seeds "
                      f"({r.settled_seeds or 'none'}), RMSE {_fmt(r.rmse_min)} to {_fmt(r.rmse_max)} m."
                      for r in t.itertuples() if r.method in unsettled]
            lines.append("")
        panels[f"{where}: RMSE [m]"] = {m: {k: float(tables[k].set_index("method").loc[m, "rmse"])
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
        f"seed, {by.get('holds in no seed', 0)} hold in no seed. The rest are seed 0's alone (they read an "
        "output only seed 0 has: the prediction horizons, the map, the capture, the adaptation study).", ""]
    changed = tested[tested.changes]
    if len(changed):
        lines += ["Claims that change status once the seeds are counted:", ""]
        lines += [f"- {r.text} ({r.claim.split('/')[0]}): {'holds' if r.seed0 else 'does not hold'} on seed 0, holds in "
                  f"{r.holds} of {r.evaluated} (seeds {r.seeds_holding or 'none'})." for r in changed.itertuples()]
    else:
        lines.append("- No claim changes status once the seeds are counted.")
    t = tested.assign(seed0=tested.seed0.map({True: "holds", False: "does not hold"}),
                      k_of_S=[f"{r.holds} of {r.evaluated}" for r in tested.itertuples()],
                      share=[f"[{r.share_low:.2f}, {r.share_high:.2f}]" for r in tested.itertuples()])
    return lines + ["", "share: the share of training runs where the claim holds, 95 % Clopper-Pearson interval from k "
                    f"of S (S of S bounds it below by {clopper_pearson(n_seeds, n_seeds)[0]:.2f} at S = {n_seeds}).", "",
                    markdown(t[["claim", "seed0", "k_of_S", "share", "states", "status"]]), ""]


def _monte_carlo(out: Path, s, seeds, res: OverSeeds) -> Section:
    frames, provs = {}, {}
    for k in seeds:
        d = artifacts.monte_carlo_dir(artifacts.seed_root(out, k))
        frames[k] = read_parquet(d / "episodes.parquet", _producer("monte_carlo", k))
        provs[k] = read_json(d / "provenance.json", _producer("monte_carlo", k))
    pooled, draws = seed_study.pooled_episodes(frames)
    mc = provs[0]["mc"]
    abl = min(int(p["mc"]["ablation"]["episodes"]) for p in provs.values())
    summary = seed_study.with_rate_intervals(
        summarize(pooled, mc["confidence"], mc["bootstrap_resamples"], int(provs[0]["seed"]), mc["reference"],
                  min(abl, draws)), pooled, float(mc["confidence"]), min(abl, draws))
    from ffsr.report.tables import table_mc
    controllers = provs[0]["controllers"]
    table = table_mc(summary, {"fixed": s.paper_table5, "circle": s.paper_table6}, controllers)
    res.tables |= {"table_mc_over_seeds": table, "monte_carlo_summary_over_seeds": summary}
    lines: list[Block] = [
        f"The Monte Carlo study over (plant draw, training seed) pairs: draws 0-{draws - 1} on each of the "
        f"{len(seeds)} seeds' models, the same plants, starts and targets on every seed (common random numbers), "
        f"{draws * len(seeds)} pairs per controller. Every interval of a mean is the two-stage bootstrap, over seeds "
        "and then draws (docs/statistics.md): it answers for a new training run, not for these models. A success "
        "rate's interval is Wilson's, widened by the seeds' spread (a design effect); where every run succeeds it "
        "answers for these runs, and the per-seed rates show the rest. "
        "The per-seed values are the *_seeds columns of tables/monte_carlo_summary_over_seeds.csv.", "",
        mc_markdown(table, controllers), "", markdown(_per_seed_view(summary, controllers, seeds)), "",
        *robust.lines(pooled[pooled.variant.isin(list(controllers))], controllers, draw="draw"),
        *mc_claims(summary, pooled, float(mc["confidence"]), controllers, mc["reference"], s.significance,
                   int(provs[0]["seed"])), ""]
    lines += _ablation(pooled, provs, seeds, res)
    return Section("monte_carlo_seeds", "Monte Carlo study over training seeds", lines, pooled=len(seeds))


def _per_seed_view(summary: pd.DataFrame, controllers: dict, seeds) -> pd.DataFrame:
    """Per controller, its success rate over seeds with its interval (``ffsr.studies.seeds.rate_interval``), and its
    success rate and mean RMSE on each seed's models."""
    s = summary[(summary.targets == "all") & summary.variant.isin(list(controllers))]
    rows = []
    for r in s.itertuples():
        rates, rmse = r.success_seeds.split(), r.rmse_seeds.split()
        rows.append({"controller": controllers[r.variant]["label"],
                     "success over seeds": f"{r.success_rate:.1%} [{r.success_ci_low:.1%}, {r.success_ci_high:.1%}]",
                     **{f"seed {k}": f"{float(a):.0%}, {float(b):.3g} m" for k, a, b in zip(seeds, rates, rmse)}})
    return pd.DataFrame(rows)


def _ablation(pooled: pd.DataFrame, provs: dict, seeds, res: OverSeeds) -> list[Block]:
    """Per ablation controller and model, the RMSE change against no lifting (``linear``) over the pairs both
    finished: per seed, and over seeds with its two-stage interval."""
    p, main_model = provs[0]["mc"], provs[0]["controller"]["model"]
    n = min(int(q["mc"]["ablation"]["episodes"]) for q in provs.values())
    part = pooled[pooled.draw < n]
    grids = Grids(part)
    settings = (float(p["confidence"]), int(p["bootstrap_resamples"]), int(provs[0]["seed"]))
    pct = lambda x: signed(100 * x, ".1f")   # noqa: E731
    rows, lines = [], []
    for c in p["ablation"]["controllers"]:
        for m in [main_model, *p["ablation"]["models"]]:
            v, nl = (c if m == main_model else f"{c}@{m}"), f"{c}@linear"
            if m == "linear" or v not in grids.by_variant or nl not in grids.by_variant:
                continue
            est = relative(grids, v, nl, "rmse", *settings)
            per = {k: x for k, x in zip(grids.seeds, est.per_seed) if np.isfinite(x)}
            if len(per) < len(grids.seeds):   # a model trained for some seeds only (the B(z) model: seed 0)
                est = relative(Grids(part[part.train_seed.isin(list(per))]), v, nl, "rmse", *settings)
            rows += [{"controller": c, "model": m, "seed": k, "change_vs_linear": x} for k, x in per.items()]
            lower = sum(x < 0 for x in per.values())
            over = (f"over the {len(per)} seeds (two-stage)" if len(per) > 1 else
                    f"on seed {next(iter(per))} alone (the model trained for it only)")
            # the gain over no lifting, as the ablation's claim reads it (positive: a lower RMSE than no lifting)
            lines.append(f"- {c} on {m}: RMSE gain {pct(-est.value)} % [{pct(-est.high)}, {pct(-est.low)}] {over}. "
                         "Per seed " + ", ".join(f"{k}: {pct(-x)} %" for k, x in per.items()) +
                         f"; lower than no lifting in {lower} of {len(per)}.")
    if not rows:
        return ["No model ablation with the no-lifting model on every seed: nothing to compare."]
    res.tables["ablation_over_seeds"] = pd.DataFrame(rows)
    return ["**The closed-loop model ablation over seeds**: each model's RMSE gain over no lifting, same controller, "
            f"the first {n} draws, over the pairs both finished. The gain is 1 - its mean RMSE / no lifting's, as the "
            "ablation's claim reads it (positive: lower). tables/ablation_over_seeds.csv has the changes (model / no "
            "lifting - 1).", "", *lines, ""]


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
