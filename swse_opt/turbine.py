"""Real turbine data: manufacturer power curves and the fit of the model's turbine to them.

>>> from swse_opt.turbine import oedb_power_curve, fit_power_curve, write_override
>>> fit = fit_power_curve(oedb_power_curve("V100/1800"))          # doctest: +SKIP
>>> fit.rmse_pct, fit.values["rotor_rpm_max"]                      # doctest: +SKIP
>>> write_override(fit, "my_turbine.toml")                         # doctest: +SKIP

The fitting itself lives in :mod:`swse_opt.power_curve_fit`, the curve readers in
:mod:`swse_opt.power_curves`; the workflow is described in ``docs/turbine-fitting.md``.
"""

from __future__ import annotations

from .power_curve_fit import (
    PowerCurveFit,
    fit_power_curve,
    fitted_set,
    model_power_curve,
    turbulent_average,
    write_override,
)
from .power_curves import PowerCurve, load_power_curve_csv, oedb_power_curve, oedb_turbine_names

__all__ = ["PowerCurve", "PowerCurveFit", "fit_power_curve", "fitted_set", "load_power_curve_csv",
           "model_power_curve", "oedb_power_curve", "oedb_turbine_names", "turbulent_average",
           "write_override"]
