"""``controller.backend=auto`` (the studies' default) degrades, never stops: where numpy's OpenBLAS functions, numba
or daqp's ABI are missing, or the compiled step's self-check fails, the numpy step runs with one line saying why;
``numba`` asked by name still ends in the one-line error; the store key holds the backend unless the check passed
(``ffsr.backend``)."""
import json

import numpy as np
import pytest

from ffsr import artifacts
from ffsr import backend as backend_choice
from ffsr.config import ConfigError, PlantSettings
from tests.conftest import TINY_CAPTURE
from tests.stage_utils import group, inputs_only, run_stage

pytest.importorskip("numba")


@pytest.fixture
def plant():
    return group(PlantSettings, "control_case1")


@pytest.fixture
def no_openblas(monkeypatch):
    """numpy's OpenBLAS without the functions the kernels call (a numpy built on another BLAS)."""
    from ffsr.control import compiled

    def missing():
        raise compiled.CompiledBackendError("controller.backend: numpy's OpenBLAS has no 64-bit cblas_sgemv")

    monkeypatch.setattr(compiled, "blas", missing)


@pytest.fixture
def other_daqp(monkeypatch):
    """daqp 0.12.0 installed: not the release whose structs the kernel's QP is written for."""
    from ffsr.control import compiled_qp

    real = compiled_qp.metadata.version
    monkeypatch.setattr(compiled_qp.metadata, "version", lambda name: "0.12.0" if name == "daqp" else real(name))
    compiled_qp._library.cache_clear()
    yield
    compiled_qp._library.cache_clear()


@pytest.fixture
def off_by_a_bit(monkeypatch):
    """A compiled DK-FOSMC whose torque is one part in 1e12 off numpy's (what a broken build would do)."""
    from ffsr.control import compiled

    kernel = compiled.fosmc_torque

    def nudged(*args):
        kernel(*args)
        args[-1][0] *= 1.0 + 1e-12

    monkeypatch.setattr(compiled, "fosmc_torque", nudged)


def _asking(setup, backend):
    return setup.with_settings(setup.settings.replace(backend=backend))


@pytest.mark.parametrize("asked", ["auto", "numba"])
def test_where_the_compiled_step_checks_out_it_runs(tiny_setup, plant, asked):
    setup, choice = backend_choice.choose(_asking(tiny_setup, asked), plant)
    assert (choice.runs, choice.check, choice.note, choice.key) == ("numba", "passed", "", None)
    assert setup.settings.backend == "numba" and setup.build("tfo_mpc", plant).compiled is not None


def test_the_numpy_step_is_not_checked(tiny_setup, plant):
    setup, choice = backend_choice.choose(_asking(tiny_setup, "numpy"), plant)
    assert (choice.runs, choice.check, choice.key) == ("numpy", "not run", None) and setup.settings.backend == "numpy"


def test_without_numpys_openblas_auto_runs_numpy_and_numba_by_name_is_refused(tiny_setup, plant, no_openblas):
    setup, choice = backend_choice.choose(_asking(tiny_setup, "auto"), plant)
    assert (choice.runs, choice.check, choice.key) == ("numpy", "not run", None)
    assert choice.note == "controller.backend: numpy's OpenBLAS has no 64-bit cblas_sgemv: the numpy step runs"
    assert setup.build("tfo_mpc", plant).compiled is None
    with pytest.raises(ConfigError, match=r"^controller.backend: numpy's OpenBLAS has no 64-bit cblas_sgemv$"):
        backend_choice.choose(_asking(tiny_setup, "numba"), plant)


def test_without_numba_auto_runs_numpy(tiny_setup, plant, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_numba(name, *args, **kwargs):
        if name == "numba" or name.startswith("numba.") or name == "ffsr.control.compiled" or (
                name == "ffsr.control" and args[2] and "compiled" in args[2]):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_numba)
    setup, choice = backend_choice.choose(_asking(tiny_setup, "auto"), plant)
    assert choice.runs == "numpy" and choice.note.startswith("controller.backend: numba cannot be imported here")
    with pytest.raises(ConfigError, match="^controller.backend: numba cannot be imported here"):
        backend_choice.choose(_asking(tiny_setup, "numba"), plant)


def test_another_daqp_release_runs_numpy_under_auto(tiny_setup, plant, other_daqp):
    daqp = _asking(tiny_setup, "auto")
    daqp = daqp.with_settings(daqp.settings.replace(qp_solver="daqp"))
    setup, choice = backend_choice.choose(daqp, plant)
    assert (choice.runs, choice.check) == ("numpy", "not run")
    assert choice.note == ("controller.backend: daqp 0.12.0 is not the release the compiled step's QP calls (0.11.0): "
                           "the numpy step runs")
    by_name = daqp.with_settings(daqp.settings.replace(backend="numba"))
    setup, choice = backend_choice.choose(by_name, plant)       # asked by name: compiled, the QP outside the kernel
    assert (choice.runs, choice.check) == ("numba", "passed") and "daqp's Python interface" in choice.note
    assert not setup.build("tfo_mpc", plant).solves_in_kernel


def test_a_failed_self_check_runs_numpy_under_auto_and_keys_apart_by_name(tiny_setup, plant, off_by_a_bit):
    setup, choice = backend_choice.choose(_asking(tiny_setup, "auto"), plant)
    assert choice.runs == "numpy" and choice.key is None and setup.settings.backend == "numpy"
    assert choice.check.startswith("failed: dk_fosmc on dkn_d16: the torques differ at step 0")
    assert choice.note.startswith("controller.backend: the compiled step's self-check failed (dk_fosmc on dkn_d16")
    setup, choice = backend_choice.choose(_asking(tiny_setup, "numba"), plant)
    assert choice.runs == "numba" and choice.key.startswith("numba (failed: dk_fosmc on dkn_d16")


def test_the_self_check_compares_every_controller_on_every_model_it_runs_on(tiny_setup, plant, monkeypatch):
    built = []
    real = type(tiny_setup).build

    def build(self, method, plant, model=None, adapt=None):
        built.append((method, model, self.settings.backend))
        return real(self, method, plant, model, adapt)

    monkeypatch.setattr(type(tiny_setup), "build", build)
    assert backend_choice.self_check(_asking(tiny_setup, "numba"), plant) is None
    runs_on = {m: list(tiny_setup.lifted) if spec.uses_model else [tiny_setup.settings.model]
               for m, spec in tiny_setup.specs.items()}
    assert set(built) == {(m, model, b) for m, models in runs_on.items() for model in models
                          for b in ("numpy", "numba")}
    assert len(tiny_setup.specs) == 4 and set(tiny_setup.lifted) == {"dkn_d16", "linear"}
    assert runs_on["exp_ctfosmc"] == ["dkn_d16"] and runs_on["tfo_mpc"] == ["dkn_d16", "linear"]


def _capture(out, tmp_path):
    work = inputs_only(out, tmp_path / "out")
    code, err = run_stage("pipelines.capture", f"out_dir={work}", *TINY_CAPTURE, "record.enabled=false")
    provenance = json.loads((artifacts.capture_dir(work) / "provenance.json").read_text())
    return code, [line for line in err.splitlines() if line.startswith(("note:", "error:"))], provenance


@pytest.mark.parametrize("hidden", ["no_openblas", "other_daqp"])
def test_a_study_stage_finishes_on_the_numpy_step_with_one_line(capture_out, tmp_path, request, hidden):
    out, _ = capture_out
    request.getfixturevalue(hidden)
    code, lines, provenance = _capture(out, tmp_path)
    assert code == 0 and len(lines) == 1 and lines[0].endswith(": the numpy step runs"), lines
    assert provenance["controller_backend"] == "numpy"
    assert provenance["controller_backend_choice"] == {"asked": "auto", "runs": "numpy", "self_check": "not run"}


def test_a_study_stage_keeps_its_self_check_in_its_provenance(capture_out, tmp_path):
    out, _ = capture_out
    code, lines, provenance = _capture(out, tmp_path)
    assert code == 0 and lines == []
    assert provenance["controller_backend_choice"] == {"asked": "auto", "runs": "numba", "self_check": "passed"}
    first = json.loads((artifacts.capture_dir(out) / "provenance.json").read_text())
    assert provenance["store_key"] == first["store_key"]        # a checked compiled step keys as the numpy step


def test_a_tables_slots_start_after_its_head_and_its_work_blocks_do_not_overlap():
    """The named offsets of ``ffsr.control.compiled``: the table's slots after the BLAS functions and numpy's loops
    (which a fresh table fills, and nothing else), the work arrays' blocks end to end."""
    from ffsr.control import compiled

    head = len(compiled._NAMES) + len(compiled._LOOPS)
    assert (compiled.TANH_F32, compiled.T_WORK) == (head - 1, head)
    table = compiled.Table()
    assert len(table.slots) == compiled.T_HEAD and np.all(table.slots[:head] != 0)
    assert np.count_nonzero(table.slots[head:]) == 1 and table.slots[compiled.T_WORK] == table.work.ctypes.data
    assert len(table.work) == compiled.W_SIZE == 123 and compiled.E_SIZE == 222   # the sizes the kernels index
