"""``controller.backend``: numpy (the reference step) or numba (``ffsr.control.compiled``), checked once, up front."""
from __future__ import annotations

from ffsr.config import ConfigError


def compiled():
    """The compiled kernels' module, its BLAS found; a one-line ConfigError where numba or numpy's OpenBLAS is missing."""
    try:
        from ffsr.control import compiled as compiled_step
    except ImportError as e:
        raise ConfigError(f"controller.backend: numba cannot be imported here ({e}); pip install numba, or "
                          "controller.backend=numpy") from None
    compiled_step.blas()
    return compiled_step
