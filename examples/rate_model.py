"""An example plug-in model: the joints as rate integrators with a fitted input gain, no lifting.

theta+ = theta + dT dtheta,  dtheta+ = dtheta + G u + g   (least squares for G (6, 6) and g (6,))

A 42-parameter structured model of the arm, written as a ``ffsr.interfaces.LiftedModel`` of dimension 13
(x and a constant 1, which carries the drift g), fitted on the training split when a stage loads it. It
shows what a researcher writes to compare a model: this module and examples/conf/plugins/examples.yaml.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from ffsr import artifacts, data
from ffsr.learn.registry import ModelSpec
from ffsr.schema import Real, Settings, param


class RateModelSettings(Settings):
    KEY: ClassVar[str] = "plugins.rate_model"
    dt: Real = param("s", gt=0, doc="the data's control period")


@dataclass(frozen=True)
class RateModel:
    A: np.ndarray     # (13, 13)
    B: np.ndarray     # (13, 6)
    C: np.ndarray     # (12, 13)
    state_dependent_input = False

    @property
    def d(self) -> int:
        return self.A.shape[0]

    def lift(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate([x, [1.0]])

    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        return self.B


def fit(out: Path, settings: RateModelSettings) -> RateModel:
    dt = settings.dt
    train = artifacts.load_dataset(out)[0]["train"]
    s = data.window_starts(train.traj.to_numpy(), 2)
    dth = train[data.DTHETA].to_numpy(float)
    u = train[data.TORQUE].to_numpy(float)
    X = np.hstack([u[s], np.ones((len(s), 1))])
    coef = np.linalg.lstsq(X, dth[s + 1] - dth[s], rcond=None)[0]      # (7, 6): [G'; g']
    Am = np.eye(13)
    Am[:6, 6:12] = dt * np.eye(6)
    Am[6:12, 12] = coef[6]
    Bm = np.zeros((13, 6))
    Bm[6:12] = coef[:6].T
    return RateModel(Am, Bm, np.eye(12, 13))


def train_split(out: Path) -> list[Path]:
    return [artifacts.dataset_dir(out) / "train.parquet"]


def spec(name: str) -> ModelSpec:
    """The plug-in's declaration (``_target_`` of its yaml); its settings (``dt``) come from the yaml node."""
    return ModelSpec(name, "lifted", "rate integrators, fitted gain (plug-in)", fit, train_split,
                     settings=RateModelSettings)
