"""Calibration of the turbine to the paper's case-1 operating point.

The paper gives no turbine data; it reports 0.48 pu DFIG power at 9 m/s (case 1). With the
MATLAB Cp surface the blade radius ``R`` and the gear ratio are chosen so that the steady MPPT
point at ``v`` (friction included) delivers ``p_target`` with the generator at ``omega_target``.
"""

from __future__ import annotations

from scipy.optimize import fsolve

from ..params import SystemParams
from ..steady.operating_point import turbine_equilibrium

__all__ = ["calibrate_turbine"]


def calibrate_turbine(p: SystemParams, v_mps: float = 9.0, p_target_pu: float = 0.48,
                      omega_target_pu: float = 0.9) -> tuple[float, float]:
    """Blade radius (m) and gear ratio (-) giving ``p_target_pu`` at ``omega_target_pu``.

    Returns
    -------
    (R_m, gear_ratio) : tuple of float
    """
    t = p.turbine

    def residual(z):
        q = p.replace(turbine__R=float(z[0]), turbine__gear_ratio=float(z[1]))
        w, _, pe = turbine_equilibrium(q, v_mps)
        return [pe - p_target_pu, w - omega_target_pu]

    R, N = fsolve(residual, [t.R, t.gear_ratio], xtol=1e-12)
    return float(R), float(N)
