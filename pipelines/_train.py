"""What the two training stages share with Hydra: how many jobs a sweep runs at once."""
from __future__ import annotations


def concurrent_jobs() -> int:
    """Jobs Hydra runs at once on this machine: the joblib launcher's n_jobs in a multirun sweep (joblib's
    meaning: -1 every core, -2 all but one; its default -1), 1 for a single run or a launcher that gives each job
    its own machine (submitit_slurm)."""
    import os

    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.MULTIRUN:
        return 1
    n = HydraConfig.get().launcher.get("n_jobs", 1)
    n = -1 if n is None else int(n)
    return max(1, n if n > 0 else (os.cpu_count() or 1) + 1 + n)
