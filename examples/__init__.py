"""Plug-ins from outside the package: a controller (lqr.py) and a learned model (rate_model.py), brought in
by examples/conf/plugins/examples.yaml with no edit of ffsr/, pipelines/ or conf/ (docs/architecture.md)."""
