"""The turbine-fit study printed in the README: three OpenEnergy-database power curves."""

from __future__ import annotations

__all__ = ["TURBINES", "turbine_fit_table"]

TURBINES = ("E-82/2000", "V90/2000", "V100/1800")


def turbine_fit_table(turbines=TURBINES, cp_source: str = "scale",
                      turbulence_intensity: float = 0.10):
    """Fit each turbine's OpenEnergy-database curve (needs windpowerlib) on ``paper-1p5mw``.

    Returns
    -------
    pandas.DataFrame
        One row per turbine: RMSE (% of rated) of the turbulence-averaged and of the steady
        model curve, cut-in to cut-out, and the fitted radius, gear ratio, rotor speed range,
        tip speed and Cp scale.
    """
    import pandas as pd

    from ..turbine import fit_power_curve, oedb_power_curve

    rows = []
    for name in turbines:
        f = fit_power_curve(oedb_power_curve(name), cp_source=cp_source,
                            turbulence_intensity=turbulence_intensity)
        v = f.values
        rows.append({"turbine": name, "points": len(f.v_mps),
                     "v_range_mps": f"{f.v_mps[0]:g}-{f.v_mps[-1]:g}",
                     "rmse_pct": round(f.rmse_pct, 2), "rmse_steady_pct": round(f.rmse_steady_pct, 2),
                     "R_m": v["R_m"], "gear_ratio": round(v["gear_ratio"], 2),
                     "rotor_rpm": f"{v['rotor_rpm_min']:.1f}-{v['rotor_rpm_max']:.1f}",
                     "tip_speed_mps": round(v["tip_speed_mps"], 1),
                     "cp_scale": round(v["cp_scale"], 3)})
    return pd.DataFrame(rows)
