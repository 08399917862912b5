"""The README and docs/ say what is: no word of them names a commit, no sentence narrates the project's history,
and the stage-time table of docs/running.md is the one tools/stage_times.py makes from the committed run's
timings; the README stays short."""
from __future__ import annotations

import re
import subprocess
import sys

import pytest

from tests.stage_utils import ROOT

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# phrases that only narrate history (a word such as "before" has physical and ordering senses, so it is not here)
HISTORY = re.compile(r"\b(as before|this stop|last round|no longer|the old behaviour|issue \d+|closing note)\b", re.I)


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def in_git():
    if _git("rev-parse", "--git-dir").returncode != 0:
        pytest.skip("not a git checkout")


def test_no_word_of_the_docs_is_a_commit(in_git):
    words = sorted({w for f in DOCS for w in re.findall(r"\b[0-9a-f]{7,40}\b", f.read_text())})
    commits = [w for w in words if _git("rev-parse", "--verify", "-q", f"{w}^{{commit}}").returncode == 0]
    assert not commits, commits


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_the_docs_narrate_no_history(doc):
    hits = [f"{doc.name}:{i}: {line.strip()}" for i, line in enumerate(doc.read_text().splitlines(), 1)
            if HISTORY.search(line)]
    assert not hits, hits


def test_the_stage_times_are_generated_from_the_committed_timings(in_git):
    res = subprocess.run([sys.executable, "tools/stage_times.py", "--check"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr


def test_the_stage_time_block_renders_a_committed_run():
    sys.path.insert(0, str(ROOT))
    from tools import stage_times

    machine = {"cpu": "AMD EPYC", "simd": "AVX2", "cores": 2, "kernels": "pinned"}
    text = stage_times.block({"simulate.json": {"stage": "simulate", "wall_time_s": 36.7, "finished_unix": 1.0,
                                                "machine": machine},
                              "tables.json": {"stage": "tables", "wall_time_s": 2.0, "finished_unix": 2.0,
                                              "machine": machine}})
    assert "| simulate | 36.7 |" in text and "| **total** | **38.7** (0.6 min) |" in text
    assert "Measured on AMD EPYC (AVX2, 2 cores, kernels pinned)." in text
    assert stage_times.block({}).splitlines()[1] == stage_times.NONE


def test_the_monte_carlo_doc_states_the_studys_defaults():
    """docs/monte_carlo.md names the defaults of conf/mc/default.yaml as they are: the ablation's episodes, its
    fixed/circle split, controllers and models, the study's length, success band and bootstrap resamples."""
    import yaml

    mc = yaml.safe_load((ROOT / "conf" / "mc" / "default.yaml").read_text())
    doc = " ".join((ROOT / "docs" / "monte_carlo.md").read_text().split())
    abl = mc["ablation"]
    assert doc.lower().count(f"episodes 0..{abl['episodes'] - 1}") == 2 and "0..29" not in doc
    half = abl["episodes"] // 2
    assert f"{half}/{abl['episodes'] - half} in the ablation subset" in doc
    names = {"tfo_mpc": "TFO-MPC", "dk_mpc": "DK-MPC", "dk_fosmc": "DK-FOSMC"}
    assert "(default " + " and ".join(names[c] for c in abl["controllers"]) + ")" in doc
    readings = yaml.safe_load((ROOT / "conf" / "readings" / "default.yaml").read_text())
    assert abl["readings"] == "${readings.gains}" and all(f"`{r}`" in doc for r in readings["gains"])
    models = doc[doc.index("of `mc.ablation.models` (default"):doc.index("the Jacobian model unchanged")]
    assert [m for m in abl["models"] if f"`{m}`" in models] == abl["models"]
    assert f"The episodes last {mc['duration']:g} s" in doc and f"<= {mc['success_tolerance'] * 100:g} cm" in doc
    assert f"({mc['bootstrap_resamples']} resamples, seeded)" in doc


def test_the_readme_is_short_and_every_relative_link_of_the_docs_resolves():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150
    broken = []
    for doc in DOCS:
        for target in re.findall(r"\]\(([^)#\s]+)\)", doc.read_text()):
            if "://" in target or target.startswith("outputs/") or "/outputs/" in target:
                continue   # a web page, or an output of a run (not in every checkout)
            if not (doc.parent / target).exists():
                broken.append(f"{doc.name}: {target}")
    assert not broken, broken
