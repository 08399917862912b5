"""Benchmarks, each measured side by side in one run and returned as a :class:`BenchResult`
(``python -m pipelines.benchmark sim|learn|train|control``)."""
