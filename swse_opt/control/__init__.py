"""Control design on the closed loop: linearization, PI tuning rules, margins, droop sweeps.

* :func:`linearize` -> :class:`LinearModel` (a python-control ``StateSpace`` with exact CasADi
  Jacobians at a steady N- or E-mode operating point);
* tuning rules :func:`imc_pi`, :func:`symmetric_optimum_pi`, :func:`second_order_pi`, the pitch
  plant and gain schedule (:func:`pitch_plant`, :func:`pitch_gain_schedule`), and
  :func:`loop_margins` (stability-checked margins);
* :func:`droop_sweep`: the E-mode loop's damping over the eq. (18) droop parameter.
"""

from .droop import droop_sweep
from .linear import DEFAULT_INPUTS, DEFAULT_OUTPUTS, LinearModel, linearize
from .tuning import (
    imc_pi,
    implied_second_order,
    loop_margins,
    pitch_gain_schedule,
    pitch_plant,
    second_order_pi,
    symmetric_optimum_pi,
)

__all__ = ["LinearModel", "linearize", "DEFAULT_INPUTS", "DEFAULT_OUTPUTS", "imc_pi",
           "symmetric_optimum_pi", "second_order_pi", "implied_second_order", "pitch_plant",
           "pitch_gain_schedule", "loop_margins", "droop_sweep"]
