"""The Monte Carlo robustness study (docs/monte_carlo.md): per-episode draws, the episode runner, the
episode store that shards and resumes, and the statistics."""
