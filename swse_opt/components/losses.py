"""Chain losses between the DFIG terminals and the electrolyzer (transformer, 24-UR, IPBC, BoP).

``P_loss = (c0 + c1 p + c2 p^2) P_base`` with ``p = P_dfig / P_base``; the paper reports about
17 % between DFIG and AEL at 0.48 pu (case 1), which the default set reproduces with
``c0 = 0.02``, ``c1 = 0.125``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..params import LossParams

__all__ = ["chain_loss_pu", "ael_power_from_dfig_pu", "dfig_power_for_ael_pu"]


def chain_loss_pu(p_dfig_pu, loss: LossParams):
    """Chain loss (pu of P_base) at DFIG output ``p_dfig_pu`` (pu); numpy or CasADi."""
    return loss.c0 + loss.c1 * p_dfig_pu + loss.c2 * p_dfig_pu ** 2


def ael_power_from_dfig_pu(p_dfig_pu, loss: LossParams):
    """Power reaching the electrolyzer (pu) for DFIG output ``p_dfig_pu`` (pu), floored at 0."""
    p = p_dfig_pu - chain_loss_pu(p_dfig_pu, loss)
    if isinstance(p, (ca.SX, ca.MX, ca.DM)):
        return ca.fmax(p, 0.0)
    return np.maximum(p, 0.0)


def dfig_power_for_ael_pu(p_ael_pu, loss: LossParams):
    """DFIG output (pu) that delivers ``p_ael_pu`` (pu) to the electrolyzer.

    The smaller root of ``c2 p^2 - (1 - c1) p + (c0 + p_ael) = 0`` (numpy or CasADi).
    """
    b = 1.0 - loss.c1
    rhs = loss.c0 + p_ael_pu
    if loss.c2 == 0.0:
        return rhs / b
    sqrt = ca.sqrt if isinstance(p_ael_pu, (ca.SX, ca.MX, ca.DM)) else np.sqrt
    return (b - sqrt(b * b - 4.0 * loss.c2 * rhs)) / (2.0 * loss.c2)
