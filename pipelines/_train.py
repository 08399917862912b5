"""What the two training stages share with Hydra: how many jobs a sweep runs at once."""
from __future__ import annotations


def concurrent_jobs() -> int:
    """Jobs Hydra runs at once: the launcher's n_jobs in a multirun sweep, else 1."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.MULTIRUN:
        return 1
    return int(HydraConfig.get().launcher.get("n_jobs", 1) or 1)
