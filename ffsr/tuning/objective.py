"""The one objective every tuning study minimises: the mean over the tuning draws of an episode's cost.

A run that ends in the success band (the Monte Carlo's: mean EE error over the final window below
``mc.success_tolerance``) costs its RMSE over its initial error, capped at 1: in [0, 1], the tracking of the whole run
relative to how far it started. A run that does not costs ``MISSED`` plus its final error over its initial error, capped
at 1: in [10, 11], so a gain that loses one draw of 32 scores worse than one that reaches every draw however slowly,
and among the runs that miss, the closer ones cost less. Effort is not in the objective (docs/tuning.md).
"""
from __future__ import annotations

import numpy as np

MISSED = 10.0   # the cost of a run that does not reach the band, above any that does [-]


def episode_cost(rmse: float, initial_error: float, final_error: float, reached: bool) -> float:
    """One run's cost (module docstring); lengths in m."""
    scale = max(float(initial_error), 1e-12)
    if reached:
        return float(min(rmse / scale, 1.0))
    closeness = final_error / scale if np.isfinite(final_error) else 1.0
    return MISSED + float(min(closeness, 1.0))
