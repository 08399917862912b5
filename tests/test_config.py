"""Every config group composes and validates; bad values name their key."""
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from ffsr.config import ConfigError, ExcitationSettings, SimSettings
from pipelines._app import plain
from tests.stage_utils import CONF


def composed(name, overrides=()):
    GlobalHydra.instance().clear()
    with initialize_config_dir(str(CONF), version_base=None):
        return compose(name, overrides=list(overrides))


@pytest.mark.parametrize("override, key", [
    ("sim.dt=0", "sim.dt"), ("sim.dt=-0.01", "sim.dt"), ("sim.substeps=0", "sim.substeps"),
    ("sim.num_trajectories=0", "sim.num_trajectories"), ("sim.steps=1", "sim.steps"),
    ("sim.torque_limit=nan", "sim.torque_limit"), ("sim.substeps=2.5", "sim.substeps"),
    ("sim.excitation.time_constant=0.01", "sim.excitation.time_constant"),
    ("sim.mismatch.mass_scale=-1", "sim.mismatch.mass_scale"),
])
def test_bad_sim_values_are_named(override, key):
    cfg = composed("simulate", [override])
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        s = SimSettings.from_dict(plain(cfg, "sim"))
        ExcitationSettings.from_dict(plain(cfg, "sim"), dt=s.dt)


def test_default_groups_validate():
    from pipelines import simulate

    robot, sim, ex, rec = simulate.settings(composed("simulate"))
    assert sim.dt == 0.01 and sim.substeps == 10 and ex.num_trajectories == 20 and ex.steps == 5000
    assert robot.total_mass == pytest.approx(58.9939)
