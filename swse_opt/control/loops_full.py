"""The PI loops of the full-fidelity model (:mod:`swse_opt.simulation.full_loop`).

The full model derives its converter gains from the bandwidth data of ``[msc]``, ``[lsc]`` and
``[pll]`` (:func:`swse_opt.control.converter_tuning.converter_gains`), so these loops carry
``gains_of`` instead of parameter keys: their plants are broken algebraically at the PI output
of the model as built (:func:`swse_opt.control.loops.loop_plant`), their error signal is the
integrator's derivative over ``ki`` (the full model's PIs have no anti-windup), and
:func:`swse_opt.control.tune` reports the gains its rules give on the exact plants next to the
model's own, without writing them.
"""

from __future__ import annotations

import math

from ..params import SystemParams
from .loops import Fidelity, LoopSpec, register_fidelity, register_loop

__all__ = ["FULL_LOOPS"]


def _gains(p: SystemParams):
    from .converter_tuning import converter_gains

    return converter_gains(p)


def _full(p: SystemParams):
    from ..simulation.full_params import full_fidelity_params

    return full_fidelity_params(p)


def _build(p: SystemParams):
    from ..simulation.full_loop import build_full_loop

    return build_full_loop(p)


def _steady(model, params, v_wind, mode):
    from .loops import _reduced_steady

    return _reduced_steady(model, params, v_wind, mode)


def _sampling_limit(section: str):
    def limit(p):
        f = getattr(_full(p), section).f_s
        return 2 * math.pi * f / 10.0, f"crossover at most f_s/10 with [{section}] f_s = {f:g} Hz"
    return limit


register_fidelity("full", Fidelity(build=_build, steady=_steady))

_I = ("V/A", "V/(A*s)")
FULL_LOOPS = (
    LoopSpec(name="msc_current_d", fidelity="full", kp=None, ki=None, gain_units=_I,
             description="MSC rotor-current PI, d axis (active power)", integrator="x_rd",
             error=None, mode="N", design_wind=9.0,
             default_target=lambda p: {"bandwidth_rad_s": _full(p).msc.alpha_i},
             outer=("msc_power",), max_crossover=_sampling_limit("msc"),
             reference=lambda p, s: p.base.I_peak,
             gains_of=lambda p: (_gains(p).kp_ir, _gains(p).ki_ir)),
    LoopSpec(name="msc_current_q", fidelity="full", kp=None, ki=None, gain_units=_I,
             description="MSC rotor-current PI, q axis (stator-voltage orientation)",
             integrator="x_rq", error=None, mode="N", design_wind=9.0,
             default_target=lambda p: {"bandwidth_rad_s": _full(p).msc.alpha_i},
             outer=("msc_orientation",), max_crossover=_sampling_limit("msc"),
             reference=lambda p, s: p.base.I_peak,
             gains_of=lambda p: (_gains(p).kp_ir, _gains(p).ki_ir)),
    LoopSpec(name="lsc_current_d", fidelity="full", kp=None, ki=None, gain_units=_I,
             description="LSC current PI, d axis", integrator="x_gd", error=None, mode="N",
             design_wind=9.0,
             default_target=lambda p: {"crossover_rad_s": _full(p).lsc.alpha_i, "pm_deg": 60.0},
             outer=("lsc_dc", "pll"), max_crossover=_sampling_limit("lsc"),
             reference=lambda p, s: p.base.I_peak,
             gains_of=lambda p: (_gains(p).kp_ig, _gains(p).ki_ig)),
    LoopSpec(name="lsc_current_q", fidelity="full", kp=None, ki=None, gain_units=_I,
             description="LSC current PI, q axis", integrator="x_gq", error=None, mode="N",
             design_wind=9.0,
             default_target=lambda p: {"crossover_rad_s": _full(p).lsc.alpha_i, "pm_deg": 60.0},
             outer=("pll",), max_crossover=_sampling_limit("lsc"),
             reference=lambda p, s: p.base.I_peak,
             gains_of=lambda p: (_gains(p).kp_ig, _gains(p).ki_ig)),
    LoopSpec(name="msc_power", fidelity="full", kp=None, ki=None,
             gain_units=("A/W", "A/(W*s)"),
             description="MSC line-side active power loop (integral, on the rotor d current)",
             integrator="x_P", error=None, mode="N", design_wind=9.0,
             default_target=lambda p: {"bandwidth_rad_s": _full(p).msc.alpha_P},
             reference=lambda p, s: p.P_base,
             gains_of=lambda p: (0.0, _gains(p).ki_P)),
    LoopSpec(name="msc_orientation", fidelity="full", kp=None, ki=None,
             gain_units=("1/rad", "1/(rad*s)"),
             description="MSC stator-voltage orientation loop (reactive power, rotor q current)",
             integrator="x_th", error=None, mode="N", design_wind=9.0,
             default_target=lambda p: {"bandwidth_rad_s": _full(p).msc.alpha_theta},
             reference=lambda p, s: p.base.I_peak,
             gains_of=lambda p: (0.0, _gains(p).k_theta)),
    LoopSpec(name="lsc_dc", fidelity="full", kp=None, ki=None, gain_units=("A/V", "A/(V*s)"),
             description="LSC DC-link voltage PI (symmetric optimum)", integrator="x_dc",
             error=None, mode="N", design_wind=9.0,
             default_target=lambda p: {"a": _full(p).lsc.so_a},
             reference=lambda p, s: p.converter.U_dc,
             gains_of=lambda p: (_gains(p).kp_dc, _gains(p).ki_dc)),
    LoopSpec(name="pll", fidelity="full", kp=None, ki=None,
             gain_units=("rad/s", "rad/s^2"), description="SRF-PLL angle loop",
             integrator="x_pll", error=None, mode="N", design_wind=9.0,
             default_target=lambda p: {"zeta": _full(p).pll.zeta,
                                       "omega_n_rad_s": _full(p).pll.omega_n},
             reference=lambda p, s: 1.0,
             gains_of=lambda p: (_gains(p).kp_pll, _gains(p).ki_pll)),
)
for _spec in FULL_LOOPS:
    register_loop(_spec)
