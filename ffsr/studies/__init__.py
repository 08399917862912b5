"""The studies beyond the paper's two cases, each a declaration the runner (``ffsr.study.runner``) runs: the
Monte Carlo study, the robustness map, the satellite-capture scenario, online self-learning. Their draws share
``draws``."""
