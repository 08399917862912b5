"""The report's pages, assembled from its sections: out_dir/report.md (the whole reproduction, figures linked) and
out_dir/tables/report.md (Tables 3-6 and their claims). Every section is generated from the numbers and from the
settings the stages ran with (their provenance.json); the choices are copied from docs/choices.md; the set-up is
read from the stages' own settings."""
from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from ffsr import artifacts
from ffsr.report import robust, study
from ffsr.report.claims import Section
from ffsr.report.closed_loop import ablation_report, case_claims, mc_claims
from ffsr.report.tables import CASE_TABLE, markdown, mc_markdown

CHOICES = Path(__file__).resolve().parents[2] / "docs" / "choices.md"


def choices(path: Path = CHOICES) -> list[str]:
    """The bullet list of docs/choices.md."""
    return [line for line in path.read_text().splitlines() if line.startswith("- ")]


def _plant_text(sim: dict) -> str:
    mm, dist = sim["mismatch"], sim["disturbance"]
    heavier = (f"masses x {mm['mass_scale']:g}, inertias x {mm['inertia_scale']:g} against the nominal model"
               if (mm["mass_scale"], mm["inertia_scale"]) != (1.0, 1.0) else "the nominal robot")
    d = (f"Delta_m(t) of amplitude {dist['amplitude']:g} N m on every joint" if dist["enabled"]
         else "no disturbance")
    return f"{heavier}, {d}"


def setup_section(cases: list[tuple[int, dict]], mc: dict) -> Section:
    """The set-up, read from the stages' own settings: ``cases`` (case, its provenance), ``mc`` the Monte Carlo's."""
    sim, ctrl, m = mc["sim"], mc["controller"], mc["mc"]
    d, tg = m["draws"], m["targets"]
    lines = [f"- Plant: dt = {sim['dt']} s, torque limit {sim['torque_limit']} N m, RK4 (Munthe-Kaas)."]
    for case, p in cases:
        lines.append(f"- Case {case}: {p['case']['reference']} reference, {p['case']['duration']:g} s, "
                     f"{p['sim']['substeps']} RK4 substeps; plant: {_plant_text(p['sim'])}.")
    lines += [
        f"- Data: {sim['num_trajectories']} random-rate trajectories x {sim['steps']} steps.",
        f"- Controllers: k_p = {ctrl['kp']}, N_p = {ctrl['horizon']}, alpha = {ctrl['alpha']}, lambda = "
        f"{ctrl['lam']}, QP {ctrl['qp_solver']}; Jacobian model {ctrl['jacobian']}, lifted model {ctrl['model']}.",
        f"- Monte Carlo: {m['episodes']} episodes of {m['duration']} s, RK4 with {sim['substeps']} substeps. "
        f"Each body's mass and inertia x U(1 -+ {d['mass_spread']}); Delta_m amplitude ~ U{tuple(d['disturbance_amplitude'])} "
        f"N m, time shift ~ U{tuple(round(x, 3) for x in d['disturbance_phase'])} s; start sim.theta0 + U(-+"
        f"{d['theta0_spread'][0]}) rad. Targets: {tg['fixed_fraction']:.0%} fixed points, the rest circles of radius "
        f"U{tuple(tg['radius'])} m at {tg['omega']:.4g} rad/s, with sigma_min(J_g) >= {tg['sigma_min']} "
        f"m/rad, starting {tuple(tg['distance'])} m away. Success: mean error over the last "
        f"{m['success_window']} s <= {m['success_tolerance']} m. Paired tests against {m['reference']}."]
    return Section("setup", "Set-up", lines)


def case_section(case: int, table: pd.DataFrame, controllers: dict, variant: str = "") -> Section:
    """One paper case (or a declared variant of it, e.g. paper_scale): its table beside the paper's, its figures and
    the paper's claims tested on it."""
    claims, notes = case_claims(case, table, controllers)
    name = artifacts.case_name(case, variant)
    title = f"Table {CASE_TABLE[case]}: case {case}" + (f" ({variant.replace('_', ' ')})" if variant else "")
    return Section(name, title,
                   [markdown(table), "", f"![{name} error](control/{name}/error.png) "
                    f"![{name} path](control/{name}/trajectory_3d.png)", "",
                    "The paper's claims on this case:", "", *claims, *notes])


def monte_carlo_sections(summary: pd.DataFrame, episodes: pd.DataFrame, table: pd.DataFrame, provenance: dict,
                         prediction: pd.DataFrame | None, significance: float) -> tuple[list[Section], pd.DataFrame]:
    """The Monte Carlo study and its closed-loop model ablation; and the ablation's table."""
    p, controllers = provenance, provenance["controllers"]
    mc = Section("monte_carlo", "Monte Carlo study", [
        mc_markdown(table, controllers), "",
        "Full intervals: tables/table_mc.csv and monte_carlo/summary.csv. ITSE grows with the run length: the MC "
        "episodes are shorter than case 2's 40 s.", "",
        *robust.lines(episodes[episodes.variant.isin(list(controllers))], controllers),
        *mc_claims(summary, episodes, float(p["mc"]["confidence"]), controllers, p["mc"]["reference"], significance,
                   int(p["seed"])),
        "", "![distributions](monte_carlo/distributions.png)", "", "![success](monte_carlo/success_vs_draw.png)"])
    t_abl, lines = ablation_report(summary, episodes, controllers, p["models"], p["controller"]["model"], significance,
                                   prediction, int(p["seed"]))
    abl = Section("ablation", "Closed-loop model ablation", ([markdown(t_abl), ""] if not t_abl.empty else []) + lines
                  + (["", "![ablation](monte_carlo/ablation.png)"] if not t_abl.empty else []))
    return [mc, abl], t_abl


def studies_sections(split: pd.DataFrame | None, timings_dir: Path) -> list[Section]:
    return [Section("split_study", "The split study (Tables 3-4 under other splits and more data)",
                    study.split_report(split)),
            Section("timings", "Stage wall times", study.timings_report(timings_dir))]


def render(sections: list[Section], level: str = "##") -> list[str]:
    out = []
    for s in sections:
        out += ["", f"{level} {s.title}", "", *s.lines()]
    return out


def front_page(summary: list[str], tables: list[str], sections: list[Section]) -> str:
    """out_dir/report.md: the claims and their verdicts first (``ffsr.report.summary``), the paper's Tables 3-6 beside
    ours, then a link to each section's page (:func:`section_page`); figures linked relative to out_dir."""
    head = ["# ffsr: the paper's claims, tested", "",
            "Generated by `python -m pipelines.tables` from the outputs of this workspace; every claim is also in "
            "claims.json, and the choices behind every number are in docs/.", "", "## The claims", "", *summary,
            "## Tables 3-6 beside the paper", "", *tables, "## Every section", "",
            *[f"- [{s.title}](report/{s.key}.md)" for s in sections]]
    return "\n".join(head) + "\n"


def section_page(section: Section) -> str:
    """out_dir/report/<key>.md: one section of the report; figures linked relative to out_dir."""
    return "\n".join([f"# {section.title}", "", "[The claims and their verdicts](../report.md)", "",
                      *section.lines()]) + "\n"


def paper_tables(t3: pd.DataFrame, t4: pd.DataFrame, cases: dict) -> list[str]:
    """Tables 3-6 as the paper prints them, ours beside (the full tables are each section's)."""
    out = ["Table 3 (DEN one-step RMSE of p_e [m]):", "",
           markdown(t3[["l", "rmse_ours_m", "rmse_paper_m"]].rename(columns={"rmse_ours_m": "ours",
                                                                             "rmse_paper_m": "paper"})), "",
           "Table 4 (DKN multi-step RMSE of x):", "",
           markdown(t4[["d", "rmse_ours", "rmse_paper"]].rename(columns={"rmse_ours": "ours", "rmse_paper": "paper"})),
           ""]
    for (c, v), t in sorted(cases.items()):
        if v:
            continue
        cols = ["method"] + [f"{k}_{w}" for k in ("rmse", "itse", "isci") for w in ("ours", "paper")]
        out += [f"Table {CASE_TABLE[c]} (case {c}; RMSE [m]):", "", markdown(t[cols]), ""]
    return out


def tables_report(learning: Section, cases: list[Section], seeds: list[Section] = ()) -> str:
    """out_dir/tables/report.md: Tables 3-6 with the paper's claims tested on them, then the same over seeds."""
    return "\n".join(["# Tables 3-6 and the paper's claims against our numbers",
                      *render([learning, *cases, *seeds[:1]])]) + "\n"


FIGURE = re.compile(r"(!\[[^\]]*\]\()([^)]+\.png)(\))")


def figure_copies(text: str) -> dict[str, str]:
    """The figures a page links (paths relative to out_dir) that live outside tables/, each with its copy's name in
    tables/figures/ (the path with '/' as '_'): the tables stage copies them there, so the report and every figure
    it shows are in git (cache: false) and open without running anything."""
    return {m.group(2): "figures/" + m.group(2).replace("/", "_") for m in FIGURE.finditer(text)
            if not m.group(2).startswith("tables/")}


def relinked(text: str, copies: dict[str, str], base: str) -> str:
    """``text`` with every figure linked to its copy under tables/ (``copies``: :func:`figure_copies`), for a page in
    ``base`` ('': out_dir, 'tables/': out_dir/tables, 'report/': out_dir/report)."""
    prefix = {"": "tables/", "tables/": "", "report/": "../tables/"}[base]

    def link(m: re.Match) -> str:
        path = m.group(2)
        inside = copies.get(path, path[len("tables/"):] if path.startswith("tables/") else path)
        return m.group(1) + prefix + inside + m.group(3)
    return FIGURE.sub(link, text)


def choices_section() -> Section:
    return Section("choices", "Choices the paper left open", choices())
