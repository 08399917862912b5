"""Stage `tables`: Tables 3-6 and the Monte Carlo table with the paper's values beside ours, the report, and every
claim's verdict as data.

Reads out_dir/models/den_l{l}/metrics.json, out_dir/models/dkn_d{d}/metrics.json and
out_dir/models/dkn_d{d}_<tables.dkn_second>/metrics.json (Table 4's second column), out_dir/prediction/{horizon.csv,
dmdc.json, provenance.json}, out_dir/control/case{n}/{metrics.csv, readings.csv, provenance.json}, out_dir/monte_carlo/{summary.csv,
episodes.parquet, provenance.json, bad_episodes.csv where mc.diagnose ran it}, and, where those stages ran (the report says "not run" otherwise), out_dir/robustness/,
out_dir/capture/ and out_dir/adaptation/; docs/split_study.csv, docs/dkn_study.csv, docs/choices.md and, not as a
dependency, out_dir/timings/. Writes out_dir/tables/{table3_den.csv, table4_dkn.csv, table4_models.csv,
table5_case1.csv, table6_case2.csv, table_mc.csv, table_mc_ablation.csv, report.md, *.png}, out_dir/report.md and
out_dir/claims.json (every claim: its text, whether it holds, its numbers; `dvc metrics show`). Every sentence is ffsr/report's; this stage only reads and writes.
"""
from __future__ import annotations

import json
import logging
import shutil
from dataclasses import replace
from pathlib import Path

import yaml
from omegaconf import DictConfig

from ffsr import artifacts, plots
from ffsr.config import StageSettings, TablesSettings, TrainSeedSettings
from ffsr.io import atomic_dir, atomic_write_text, require_file
from ffsr.plots import ablation
from ffsr.report import adaptation, bad_episodes, capture, document, learning, model_swap, robustness, seeds, threshold
from ffsr.report import metrics as report_metrics
from ffsr.report import readings as report_readings
from ffsr.report import scale as report_scale
from ffsr.report import summary as summary_page
from ffsr.report import tables as report_tables
from ffsr.report import tuning as report_tuning
from ffsr.report.claims import Section, claims_json
from ffsr.report.inputs import case_producer, read_csv, read_json, read_parquet
from pipelines._app import entry, launch, settings

log = logging.getLogger(__name__)
DOCS = Path(__file__).resolve().parent.parent / "docs"


def tracked_csv(path: Path, producer: str):
    """A study collected into docs/ (tracked in git; `python -m pipelines.<producer>` writes it), if collected."""
    return read_csv(path, producer) if path.is_file() else None


def learned_tables(out: Path, s: TablesSettings, seed: int = 0):
    """Tables 3 and 4 of training seed ``seed``'s models (the DMDc row is the prediction stage's: not trained)."""
    def metrics(name: str, producer: str, keys):
        return artifacts.load_metrics(artifacts.model_dir(out, artifacts.seeded(name, seed)) / "metrics.json",
                              producer + (f" train.seed={seed}" if seed else ""), keys)
    den_m = {l: metrics(artifacts.den_name(l), f"train_den den.hidden_layers={l}", report_tables.TABLE3_METRICS) for l in s.den_layers}
    dkn_m = {d: metrics(artifacts.dkn_name(d), f"train_dkn dkn.d={d}", report_tables.TABLE4_METRICS) for d in s.dkn_dims}
    second = {} if not s.dkn_second else {
        d: metrics(f"dkn_d{d}_{s.dkn_second}", f"train_dkn dkn={s.dkn_second} dkn.d={d}", report_tables.TABLE4_METRICS)
        for d in s.dkn_dims}
    dmdc = read_json(artifacts.prediction_dir(out) / "dmdc.json", "prediction")
    return report_tables.table3(den_m, s.paper_table3), report_tables.table4(dkn_m, s.paper_table4, dmdc, second, s.dkn_second)


def case_runs(root: Path, s: TablesSettings) -> list[tuple[int, str]]:
    """(case, variant) of every case of ``tables.cases`` and of each of its ``tables.case_variants`` that ran under
    ``root`` (a case itself is required: its stage is in the chain)."""
    return [(c, v) for c in s.cases for v in ("", *s.case_variants)
            if not v or (artifacts.control_dir(root, c, v) / "metrics.csv").is_file()]


def case_sections(root: Path, s: TablesSettings, seed: int = 0):
    """Per case of ``tables.cases`` and variant of it that ran: its table, section and provenance, from ``root`` (a
    seed's outputs); keyed (case, variant)."""
    tables, sections, provs = {}, [], []
    for c, v in case_runs(root, s):
        d = artifacts.control_dir(root, c, v)
        producer = case_producer(c, v, seed)
        prov = read_json(d / "provenance.json", producer)
        tables[c, v] = report_tables.case_table(read_csv(d / "metrics.csv", producer),
                                                getattr(s, f"paper_table{report_tables.CASE_TABLE[c]}"),
                                                prov["controllers"])
        sections.append(document.case_section(c, tables[c, v], prov["controllers"], v))
        if not v:
            provs.append((c, prov))
    return tables, sections, provs


def mc_outputs(root: Path, seed: int = 0):
    """The Monte Carlo summary, provenance and episodes of ``root`` (a seed's outputs)."""
    producer = "monte_carlo" + (f" train.seed={seed}" if seed else "")
    d = artifacts.monte_carlo_dir(root)
    return (read_csv(d / "summary.csv", producer), read_json(d / "provenance.json", producer),
            read_parquet(d / "episodes.parquet", producer))


def mc_table(summary, provenance, s: TablesSettings):
    return report_tables.table_mc(summary, {"fixed": s.paper_table5, "circle": s.paper_table6}, provenance["controllers"])


def run(cfg: DictConfig) -> dict:
    stage, s, tr = settings(cfg, StageSettings, TablesSettings, TrainSeedSettings)
    out = Path(stage.out_dir)
    t3, t4 = learned_tables(out, s)
    pred_dir = artifacts.prediction_dir(out)
    horizon, pred = read_csv(pred_dir / "horizon.csv", "prediction"), read_json(pred_dir / "provenance.json", "prediction")
    learned = learning.sections(t3, t4, s.flat_tolerance, horizon, list(pred["horizons"]), pred["split"],
                                tracked_csv(DOCS / "dkn_study.csv", "dkn_study"))
    case_tables, cases, case_prov = case_sections(out, s)
    summary, mc_prov, episodes = mc_outputs(out)
    t_mc = mc_table(summary, mc_prov, s)
    mc_sections, t_abl = document.monte_carlo_sections(summary, episodes, t_mc, mc_prov, horizon, s.significance)
    sections = [document.setup_section(case_prov, mc_prov), document.choices_section(), *learned, *cases,
                Section("paper_scale", "The cases at the paper's scale", paper_scale_lines(out, s, case_tables, cases)),
                *mc_sections, robustness.section(artifacts.robustness_dir(out), s.significance),
                capture.section(artifacts.capture_dir(out)), adaptation.section(artifacts.adaptation_dir(out), s.significance)]
    over = seeds.over_seeds(out, s, tr, claims_json(sections), lambda k: seed_claims(out, s, tr, k))
    mc_seeds = {k: report_readings.MonteCarloOutputs(o[2], o[1])
                for k, o in ((k, mc_outputs(artifacts.seed_root(out, k), k)) for k in tr.all)}
    by_reading, reading_lines = reading_verdicts(out, s, tr, mc_seeds)
    over.tables["claims_over_readings"] = by_reading
    success_curve, success_lines, success_figure = success_against_threshold(mc_seeds, by_reading, s)
    over.tables["success_vs_threshold"] = success_curve
    over.plots.append(success_figure)
    sections += [*over.sections, Section("readings", "The paper's closed-loop claims under every reading", reading_lines),
                 Section("tuning", "Every controller tuned with the same budget",
                         tuning_lines(out, tr, mc_prov, mc_seeds, by_reading)),
                 Section("threshold", "Success against its threshold", success_lines),
                 Section("bad_episodes", "Bad episodes, explained", bad_lines(out, tr, mc_prov)),
                 model_swap.section(artifacts.model_swap_dir(out), s.significance),
                 *document.studies_sections(tracked_csv(DOCS / "split_study.csv", "split_study"), out / "timings")]
    claims = claims_json(sections)
    for row in by_reading.to_dict("records"):
        if row["claim"] in claims:
            claims[row["claim"]] |= {"readings": {k: v for k, v in row.items()
                                                  if k not in ("claim", "where", "text", "verdict") and v != "-"},
                                     "verdict": row["verdict"]}
    with atomic_dir(artifacts.tables_dir(out)) as d:
        t3.to_csv(d / "table3_den.csv", index=False, float_format="%.6g")
        t4.to_csv(d / "table4_dkn.csv", index=False, float_format="%.6g")
        for (c, v), table in case_tables.items():
            table.to_csv(d / f"table{report_tables.CASE_TABLE[c]}_{artifacts.case_name(c, v)}.csv", index=False,
                         float_format="%.6g")
        t_mc.to_csv(d / "table_mc.csv", index=False, float_format="%.6g")
        learning.horizon_table(horizon, list(pred["horizons"])).to_csv(d / "table4_models.csv", index=False,
                                                                        float_format="%.6g")
        t_abl.to_csv(d / "table_mc_ablation.csv", index=False, float_format="%.6g")
        for name, table in over.tables.items():
            table.to_csv(d / f"{name}.csv", index=False, float_format="%.6g")
        readings = [c for c in by_reading.columns if c not in ("claim", "where", "text", "verdict")][1:]
        front = document.front_page(summary_page.first_screen(claims, over.tables.get("claims_over_seeds"),
                                                              len(tr.all), readings),
                                    document.paper_tables(t3, t4, case_tables), sections)
        pages = {sec.key: document.section_page(sec) for sec in sections}
        tables_page = document.tables_report(learned[0], cases, over.sections)
        copies = document.figure_copies(front + tables_page + "".join(pages.values()))
        (d / "figures").mkdir()
        for src, dst in copies.items():
            if (out / src).is_file():
                shutil.copyfile(out / src, d / dst)
        (d / "report.md").write_text(document.relinked(tables_page, copies, "tables/"))
        atomic_write_text(artifacts.claims_path(out), json.dumps(claims, indent=2, sort_keys=False) + "\n")
        write_metrics(out, claims, over.tables.get("claims_over_seeds"), case_tables, summary)
        with atomic_dir(artifacts.report_pages_dir(out)) as pages_dir:
            for key, text in pages.items():
                (pages_dir / f"{key}.md").write_text(document.relinked(text, copies, "report/"))
        # last: a failure leaves it as it was
        atomic_write_text(artifacts.report_path(out), document.relinked(front, copies, ""))
        ablation(d / "table3_den.png", list(s.den_layers), list(t3.rmse_ours_m), list(t3.rmse_paper_m),
                 "hidden layers l", "one-step RMSE of $p_e$ [m]", "Table 3: DEN")
        ablation(d / "table4_dkn.png", list(s.dkn_dims), list(t4.rmse_ours), list(t4.rmse_paper),
                 "Koopman dimension d", f"{int(t4.eval_steps.iloc[0])}-step RMSE of x", "Table 4: DKN")
        over.figures(d)
    held = sum(bool(c["holds"]) for c in claims.values() if c["holds"] is not None)
    print(f"{len(claims)} claims, {held} hold: {artifacts.claims_path(out)}, {artifacts.report_path(out)}")
    return {"table3": t3.to_dict("records"), "table4": t4.to_dict("records"), "claims": claims,
            "seeds": {k: t.to_dict("records") for k, t in over.tables.items()},
            **{artifacts.case_name(c, v): t.to_dict("records") for (c, v), t in case_tables.items()}}


def write_metrics(out: Path, claims: dict, over_seeds, case_tables: dict, summary) -> None:
    """out_dir/metrics/: what `dvc metrics show` prints (``ffsr.report.metrics``), replaced whole."""
    cases = {c: read_csv(artifacts.control_dir(out, c) / "metrics.csv", case_producer(c, "", 0))
             for c in sorted({c for c, v in case_tables if not v})}
    with atomic_dir(artifacts.metrics_dir(out)) as d:
        for folder, files in (("claims", report_metrics.claim_files(claims, over_seeds)),
                              ("controllers", report_metrics.controller_files(cases, summary))):
            (d / folder).mkdir()
            for name, keys in files.items():
                (d / folder / f"{name}.json").write_text(json.dumps(keys, sort_keys=True) + "\n")


def case_outputs(root: Path, s: TablesSettings, seed: int = 0,
                 ran_only: bool = False) -> list[report_readings.CaseOutputs]:
    """Every case (and case variant) of ``root`` (a seed's outputs) with its runs under the other readings;
    ``ran_only``: those that ran (else a case missing is an error: its stage is in the chain)."""
    out = []
    for c, v in case_runs(root, s):
        d = artifacts.control_dir(root, c, v)
        if ran_only and not (d / "metrics.csv").is_file():
            continue
        producer = case_producer(c, v, seed)
        out.append(report_readings.CaseOutputs(c, read_csv(d / "metrics.csv", producer),
                                               read_csv(d / "readings.csv", producer),
                                               read_json(d / "provenance.json", producer),
                                               getattr(s, f"paper_table{report_tables.CASE_TABLE[c]}"), v))
    return out


def reading_verdicts(out: Path, s: TablesSettings, tr: TrainSeedSettings,
                     mc: dict[int, report_readings.MonteCarloOutputs]):
    """The closed-loop claims on every seed under every reading (``ffsr.report.readings``); ``mc``: every seed's Monte
    Carlo outputs. The runs with the tuned gains (out_dir/tuned/), where they ran, are a reading of their own."""
    cases = {k: case_outputs(artifacts.seed_root(out, k), s, k) + tuned_outputs(out, s, k) for k in tr.all}
    return report_readings.over_readings(mc, cases, s.model_readings, s.significance, s.success_readings)


def paper_order(controllers: dict) -> dict:
    """``controllers`` (a provenance's) with the paper's columns first, in the paper's order, then the plug-ins."""
    return dict(sorted(controllers.items(), key=lambda kv: (kv[1]["paper_column"] is None, kv[1]["paper_column"] or 0,
                                                            kv[0])))


def tuned_mc(out: Path, seed: int) -> report_readings.MonteCarloOutputs | None:
    """Seed ``seed``'s Monte Carlo study with the tuned gains, None where it did not run."""
    root = artifacts.seed_root(out, seed, "tuned")
    if not (artifacts.monte_carlo_dir(root) / "episodes.parquet").is_file():
        return None
    _, prov, episodes = mc_outputs(root, seed)
    return report_readings.MonteCarloOutputs(episodes, prov, "tuned")


def tuned_outputs(out: Path, s: TablesSettings, seed: int) -> list:
    """Seed ``seed``'s cases and Monte Carlo study with the tuned gains, as far as they ran."""
    root = artifacts.seed_root(out, seed, "tuned")
    cases = [replace(c, gains="tuned") for c in case_outputs(root, s, seed, ran_only=True) if not c.variant]
    mc = tuned_mc(out, seed)
    return cases + ([mc] if mc is not None else [])


def tuning_lines(out: Path, tr: TrainSeedSettings, provenance: dict, mc: dict, by_reading) -> list:
    """The tuning section (``ffsr.report.tuning``) from every main controller's study and the Monte Carlo studies at
    the paper's and the tuned gains."""
    studies, paper_gains, budget = {}, {}, {}
    for c in paper_order(provenance["controllers"]):
        d = artifacts.tuning_dir(out, c)
        if not (d / "trials.csv").is_file():
            continue
        producer = f"tune controller={c}"
        prov = read_json(d / "provenance.json", producer)
        studies[c] = report_tuning.Study(read_csv(d / "trials.csv", producer),
                                         yaml.safe_load(require_file(d / "best.yaml", producer).read_text()),
                                         read_csv(d / "importance.csv", producer))
        paper_gains[c] = {g["name"]: g["base"] for g in prov["gains"]}
        budget = {"trials": prov["tune"]["trials"], "draws": prov["tune"]["draws"], "sampler": prov["tune"]["sampler"],
                  "seed": prov["tune"]["sampler_seed"]}
    labels = {c: spec["label"] for c, spec in provenance["controllers"].items()}
    tuned = {k: o.episodes for k, o in ((k, tuned_mc(out, k)) for k in tr.all) if o is not None}
    return report_tuning.section(studies, labels, paper_gains, {k: o.episodes for k, o in mc.items()}, tuned,
                                 by_reading, budget)


def success_against_threshold(mc: dict[int, report_readings.MonteCarloOutputs], by_reading, s: TablesSettings):
    """Every main controller's Monte Carlo success against its threshold over seeds (``ffsr.report.threshold``): the
    curve, the section's lines, and the figure's drawing (into the tables folder)."""
    first = mc[min(mc)].provenance
    tolerance = float(first["mc"]["success_tolerance"])
    controllers = paper_order(first["controllers"])
    labels = {c: spec["label"] for c, spec in controllers.items()}
    curve = threshold.curve({k: o.episodes for k, o in mc.items()}, list(controllers))
    names = [report_readings.tolerance_name(t) for t in s.success_readings]
    lines = threshold.lines(curve, labels, tolerance, len(mc), by_reading, names)
    return curve, lines, lambda d: plots.success_vs_threshold(d / "success_vs_threshold.png", curve, list(controllers),
                                                              labels, tolerance * 100)


def paper_scale_lines(out: Path, s: TablesSettings, case_tables: dict, cases: list) -> list:
    """The reconstruction of the paper's case scale and the cases there (``ffsr.report.scale``)."""
    path = artifacts.paper_scale_dir(out) / "reconstruction.json"
    recon = read_json(path, "paper_scale") if path.is_file() else None
    provs = {}
    for c in s.cases:
        d = artifacts.control_dir(out, c, report_scale.VARIANT)
        provs[c] = read_json(d / "provenance.json", case_producer(c, report_scale.VARIANT, 0)) \
            if (d / "provenance.json").is_file() else None
    return report_scale.section(recon, provs, case_tables, claims_json(cases))


def bad_lines(out: Path, tr: TrainSeedSettings, provenance: dict) -> list[str]:
    """The Monte Carlo's diagnosed bad episodes of every seed (``ffsr.report.bad_episodes``)."""
    frames = {}
    for k in tr.all:
        path = artifacts.monte_carlo_dir(artifacts.seed_root(out, k)) / "bad_episodes.csv"
        frames[k] = read_csv(path, "monte_carlo" + (f" train.seed={k}" if k else "")) if path.is_file() else None
    return bad_episodes.section(frames, provenance["controllers"], provenance["mc"]["reference"])


def seed_claims(out: Path, s: TablesSettings, tr: TrainSeedSettings, seed: int) -> dict:
    """The claims training seed ``seed``'s outputs can test, named as seed 0's are: Tables 3-4 where every row of
    them was trained for the seed, Tables 5-6, the Monte Carlo study and its ablation (the open-loop prediction
    column is seed 0's, so its claims are left to seed 0)."""
    root = artifacts.seed_root(out, seed)
    sections = []
    if set(s.den_layers) <= set(tr.den_layers) and set(s.dkn_dims) <= set(tr.dkn_dims):
        t3, t4 = learned_tables(out, s, seed)
        sections.append(Section("learning", "", learning.learning_claims(t3, t4, s.flat_tolerance)))
    sections += case_sections(root, s, seed)[1]
    summary, prov, episodes = mc_outputs(root, seed)
    sections += document.monte_carlo_sections(summary, episodes, mc_table(summary, prov, s), prov, None,
                                              s.significance)[0]
    return claims_json(sections)


main = entry(run, "tables")


if __name__ == "__main__":
    launch(main, "tables")
