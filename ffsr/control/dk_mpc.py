"""DK-MPC (eq. 30): the lifted-linear MPC on the error e itself, the paper's first baseline."""
from __future__ import annotations

from ffsr.control.mpc import KoopmanMPC


class DKMPC(KoopmanMPC):
    """Tracks x_d(k) over the horizon with no fractional term (``KoopmanMPC.targets`` as is)."""
