import pytest

from ffsr.io import atomic_dirs


def test_atomic_dirs_commit_all_and_leave_nothing_beside(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "old").write_text("replaced")
    with atomic_dirs(tmp_path / "a", tmp_path / "b") as (a, b):
        (a / "x").write_text("1")
        (b / "y").write_text("2")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b"]   # no staging or old folder left
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["x"] and (tmp_path / "b" / "y").read_text() == "2"


def test_atomic_dirs_failure_leaves_previous_output(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "old").write_text("keep")
    with pytest.raises(RuntimeError):
        with atomic_dirs(tmp_path / "a") as (a,):
            (a / "new").write_text("half")
            raise RuntimeError("interrupted")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["old"]


@pytest.mark.parametrize("crash_at", [0, 1, 2, 3])
def test_a_crash_during_the_commit_leaves_every_previous_output(tmp_path, monkeypatch, crash_at):
    """The renames that commit two targets fail at each point in turn (a full disk, a kill): both targets
    keep their previous files and nothing is left beside them."""
    import os

    from tests.stage_utils import tree_digest

    for name in ("a", "b"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "old").write_text(f"previous {name}")
    before = tree_digest(tmp_path)
    real, calls = os.replace, []

    def flaky(src, dst):
        calls.append(dst)
        if len(calls) == crash_at + 1:
            raise OSError("disk full during the commit")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", flaky)
    with pytest.raises(OSError, match="during the commit"):
        with atomic_dirs(tmp_path / "a", tmp_path / "b") as (a, b):
            (a / "new").write_text("1")
            (b / "new").write_text("2")
    monkeypatch.setattr(os, "replace", real)
    assert tree_digest(tmp_path) == before and sorted(p.name for p in tmp_path.iterdir()) == ["a", "b"]


def test_rerun_cli_found_beside_the_interpreter_then_on_path(monkeypatch, tmp_path):
    """A venv that is not activated: the CLI sits beside sys.executable, not on PATH; else PATH; else none."""
    import sys

    from ffsr.record import rerun_cli

    venv, elsewhere = tmp_path / "venv" / "bin", tmp_path / "elsewhere"
    for d in (venv, elsewhere):
        d.mkdir(parents=True)
        (d / "rerun").write_text("#!/bin/sh\n")
        (d / "rerun").chmod(0o755)
    monkeypatch.setattr(sys, "executable", str(venv / "python"))
    monkeypatch.setenv("PATH", str(elsewhere))
    assert rerun_cli() == str(venv / "rerun")
    (venv / "rerun").unlink()
    assert rerun_cli() == str(elsewhere / "rerun")
    monkeypatch.setenv("PATH", str(tmp_path))
    assert rerun_cli() is None
