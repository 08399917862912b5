"""How the report reads what the stages wrote: one-line errors naming the stage that writes a missing or
unreadable file."""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ffsr.io import InputDataError, require_file


def case_producer(case: int, variant: str = "", seed: int = 0) -> str:
    """The command that writes a case's outputs (a variant of it, a training seed's)."""
    return f"control_case{case}" + (f" case=case{case}_{variant}" if variant else "") + (f" train.seed={seed}" if seed else "")


def _read(path: Path, producer: str, reader):
    require_file(path, producer)
    try:
        return reader(path)
    except Exception as e:
        raise InputDataError(f"{path}: {e}") from None


def read_csv(path: Path, producer: str) -> pd.DataFrame:
    return _read(path, producer, pd.read_csv)


def read_parquet(path: Path, producer: str) -> pd.DataFrame:
    return _read(path, producer, pd.read_parquet)


def read_json(path: Path, producer: str) -> dict:
    return _read(path, producer, lambda p: json.loads(p.read_text()))


@dataclass(frozen=True)
class StageOutputs:
    """A study stage's folder ``d``: its provenance (settings, the controllers' labels) and its tables."""

    d: Path
    stage: str
    provenance: dict

    @property
    def labels(self) -> dict[str, str]:
        return {k: v["label"] for k, v in self.provenance["controllers"].items()}

    def csv(self, name: str) -> pd.DataFrame:
        return read_csv(self.d / name, self.stage)

    def parquet(self, name: str) -> pd.DataFrame:
        return read_parquet(self.d / name, self.stage)


def stage_outputs(d: Path, stage: str) -> StageOutputs | None:
    """What a study stage wrote in ``d``, or None where it has not run (the report says so)."""
    return StageOutputs(d, stage, read_json(d / "provenance.json", stage)) if (d / "provenance.json").is_file() else None


def not_run(stage: str, doc: str) -> list[str]:
    return [f"Not run: `python -m pipelines.{stage}` writes it ({doc})."]
