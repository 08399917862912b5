import pytest

from ffsr.io import atomic_dirs


def test_atomic_dirs_commit_all(tmp_path):
    with atomic_dirs(tmp_path / "a", tmp_path / "b") as (a, b):
        (a / "x").write_text("1")
        (b / "y").write_text("2")
    assert (tmp_path / "a" / "x").read_text() == "1" and (tmp_path / "b" / "y").read_text() == "2"


def test_atomic_dirs_failure_leaves_previous_output(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "old").write_text("keep")
    with pytest.raises(RuntimeError):
        with atomic_dirs(tmp_path / "a") as (a,):
            (a / "new").write_text("half")
            raise RuntimeError("interrupted")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]
    assert [p.name for p in (tmp_path / "a").iterdir()] == ["old"]


def test_rerun_cli_found_beside_the_interpreter_without_path(monkeypatch):
    """A venv that is not activated: the CLI sits beside sys.executable, not on PATH."""
    import sys
    from pathlib import Path

    from ffsr.record import rerun_cli

    beside = Path(sys.executable).parent / "rerun"
    monkeypatch.setenv("PATH", "")
    if beside.is_file():
        assert rerun_cli() == str(beside)
    else:
        assert rerun_cli() is None
