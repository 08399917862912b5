"""Shared fixtures: the real default settings from conf/, composed once per test session."""
import os

import pytest

from ffsr.config import DataGenSettings, PlantSettings, RobotParams
from tests.stage_utils import group

os.environ.setdefault("RERUN_ANALYTICS", "off")


@pytest.fixture(scope="session")
def robot() -> RobotParams:
    return group(RobotParams)


@pytest.fixture(scope="session")
def plant() -> PlantSettings:
    return group(PlantSettings)


@pytest.fixture(scope="session")
def datagen() -> DataGenSettings:
    return group(DataGenSettings)
