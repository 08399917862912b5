"""Every study's store key covers every line that decides its units' numbers, and nothing the report, a plot or
the docs hold: on a copy of the code, an edit of a controller, of a model's inference or of the plant gives each
study a new key (a new store: every unit recomputed), an edit of the report does not (``ffsr.study.store``)."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ffsr.study.store import unit_code
from tests.stage_utils import ROOT

STUDIES = ("monte_carlo", "robustness", "capture", "adaptation")

# the code of a unit of every study: what its closure must hold
UNIT_FILES = {"ffsr/cases.py", "ffsr/episode.py", "ffsr/sim.py", "ffsr/sim_compiled.py", "ffsr/metrics.py",
              "ffsr/kernels.py", "ffsr/learn/export.py", "ffsr/learn/registry.py", "ffsr/learn/adaptive.py",
              "ffsr/study/lockstep.py", "ffsr/studies/draws.py",
              *(f"ffsr/control/{p.name}" for p in (ROOT / "ffsr" / "control").glob("*.py") if p.name != "__init__.py")}
# what provably runs in no unit: the report, the figures and recordings, the runner and store (how units are run and
# kept), the statistics, the benchmarks, training, data generation, verify
NEVER = ("ffsr/report/", "ffsr/bench/", "ffsr/plots.py", "ffsr/record.py", "ffsr/study/store.py",
         "ffsr/study/runner.py", "ffsr/study/stats.py", "ffsr/learn/fit.py", "ffsr/learn/den.py", "ffsr/learn/dkn.py",
         "ffsr/datagen.py", "ffsr/verify.py", "ffsr/provenance.py")


def _closure(study: str) -> set[str]:
    return {p.relative_to(ROOT).as_posix() for p in unit_code(ROOT / "ffsr" / "studies" / f"{study}.py")}


@pytest.mark.parametrize("study", STUDIES)
def test_a_studys_key_holds_the_code_of_its_units_and_nothing_else(study):
    files = _closure(study)
    assert UNIT_FILES | {f"ffsr/studies/{study}.py"} <= files, sorted(UNIT_FILES - files)
    assert not {f for f in files if f.startswith(NEVER)}


_KEYS = """
import json, sys
from pathlib import Path
from ffsr import provenance
from ffsr.study.store import unit_code
root = Path(sys.argv[1])
print(json.dumps({s: provenance.digest(unit_code(root / "ffsr" / "studies" / f"{s}.py"), root) for s in sys.argv[2:]}))
"""


def _keys(code: Path) -> dict[str, str]:
    """The code part of each study's store key, computed by a fresh process importing the copy ``code``."""
    res = subprocess.run([sys.executable, "-c", _KEYS, str(code), *STUDIES], cwd=code, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout)


EDITS = {"a controller": "ffsr/control/tfo_mpc.py", "the compiled step": "ffsr/control/compiled.py",
         "a model's inference": "ffsr/learn/export.py", "the plant": "ffsr/sim.py",
         "the plant's compiled integrator": "ffsr/sim_compiled.py", "the loop": "ffsr/episode.py",
         "the set-up": "ffsr/cases.py"}


def test_an_edit_of_what_a_unit_runs_starts_new_stores_and_a_report_edit_does_not(tmp_path):
    code = tmp_path / "code"
    shutil.copytree(ROOT / "ffsr", code / "ffsr", ignore=shutil.ignore_patterns("__pycache__"))
    before = _keys(code)
    assert before == _keys(ROOT)                       # the key names files relative to the checkout
    for what in ("ffsr/report/document.py", "ffsr/plots.py", "ffsr/study/stats.py"):
        (code / what).write_text((code / what).read_text() + "\n# an edit of the report\n")
    assert _keys(code) == before
    for what, path in EDITS.items():
        text = (code / path).read_text()
        (code / path).write_text(text + "\n# an edit\n")
        after = _keys(code)
        assert all(after[s] != before[s] for s in STUDIES), (what, after, before)
        (code / path).write_text(text)
    assert _keys(code) == before


@pytest.mark.slow
@pytest.mark.parametrize("stage", STUDIES)
def test_a_report_edit_reruns_no_unit_and_a_controller_edit_reruns_all(stage, request, tmp_path):
    """On a copy of the code, each study stage on the tiny models: a sentence of the report changed, the stage
    reuses the session's stored units; a comment added to TFO-MPC's module, it computes every unit again."""
    from tests import conftest
    from tests.stage_utils import inputs_only, run_cli

    fixture, tiny = {"monte_carlo": ("mc_out", conftest.TINY_MC), "robustness": ("map_out", conftest.TINY_MAP),
                     "capture": ("capture_out", conftest.TINY_CAPTURE),
                     "adaptation": ("adaptation_out", conftest.TINY_ADAPT)}[stage]
    out, _ = request.getfixturevalue(fixture)
    work = inputs_only(out, tmp_path / "out")
    shutil.copytree(out / ".cache", work / ".cache")
    code = tmp_path / "code"
    for part in ("ffsr", "pipelines", "conf", "docs"):
        shutil.copytree(ROOT / part, code / part, ignore=shutil.ignore_patterns("__pycache__"))
    args = [f"out_dir={work}", *tiny, *(["record.enabled=false"] if stage != "robustness" else [])]   # the map records nothing

    def run() -> tuple[int, int]:
        res = run_cli(f"pipelines.{stage}", *args, cwd=code)
        assert res.returncode == 0, res.stderr[-2000:]
        line = next(ln for ln in (res.stdout + res.stderr).splitlines() if " to run on " in ln)
        units, rest = line.split(" units, ")
        return int(units.rsplit(" ", 1)[1]), int(rest.split(" stored, ")[1].split()[0])   # "N units, S stored, C to run"

    doc = code / "ffsr" / "report" / "document.py"
    doc.write_text(doc.read_text() + "\n# an edit of the report\n")
    units, computed = run()
    assert units > 0 and computed == 0
    tfo = code / "ffsr" / "control" / "tfo_mpc.py"
    tfo.write_text(tfo.read_text() + "\n# an edit of the controller\n")
    assert run() == (units, units)
