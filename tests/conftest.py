"""Shared fixtures: tiny, fast settings built from the real config files."""
import os

import numpy as np

from ffsr.config import ExcitationSettings

os.environ.setdefault("RERUN_ANALYTICS", "off")


def excitation(steps: int = 500, num_trajectories: int = 2, batch: int = 2) -> ExcitationSettings:
    """The default excitation of conf/sim/default.yaml with fewer, shorter trajectories."""
    from pathlib import Path

    import yaml

    raw = yaml.safe_load((Path(__file__).parent.parent / "conf" / "sim" / "default.yaml").read_text())
    raw.update(num_trajectories=num_trajectories, steps=steps)
    raw["excitation"].update(batch=batch, workers=1)
    return ExcitationSettings.from_dict(raw, dt=raw["dt"])


THETA0 = np.array([np.pi, 0.67, 0.53, -2.23, 0.0, 0.0])
