"""Scheduling plant and problem declaration: rotor model, maps, tables, transcription."""

import casadi as ca
import numpy as np
import pytest

from swse_opt.components import turbine as wt
from swse_opt.components.chain_losses import operating_chain_loss_pu
from swse_opt.components.component_losses import generator_loss_pu
from swse_opt.scheduling import (
    SchedulingPlant,
    SchedulingProblem,
    Transcription,
    availability_table,
    curtail_pitch,
    hydrogen_map,
    kinetic_energy_J,
    rotor_dynamics,
    rotor_step,
)
from swse_opt.scheduling.hydrogen_map import h2_rate_kg_s_of_pu
from swse_opt.scheduling.plant import net_aero_pu, rotor_constants
from swse_opt.steady.droop_line import droop_anchor_pu
from swse_opt.steady.operating_point import turbine_equilibrium


def test_rotor_function_matches_the_swing_equation(params):
    f = rotor_dynamics(params)
    J = params.drivetrain.J_turbine + params.drivetrain.J_gen
    wb = params.base.omega_m
    for w, v, b, pd in [(0.9, 9.0, 0.0, 0.4), (1.2, 14.0, 8.0, 1.0), (0.75, 6.0, 0.0, 0.1)]:
        pa = float(wt.aero_power(w, v, b, params))
        expected = (pa - pd * params.P_base - params.drivetrain.F_friction * (wb * w) ** 2) / (
            J * wb ** 2 * w)
        assert float(f(w, v, b, pd)) == pytest.approx(expected, rel=1e-12)
        assert net_aero_pu(params, w, v, b) == pytest.approx(
            pa / params.P_base - rotor_constants(params).f_pu * w ** 2, rel=1e-12)
    assert isinstance(f, ca.Function) and f.name() == "rotor"


def test_equilibrium_is_a_flat_run_and_rk4_converges(params):
    w, beta, p_e = turbine_equilibrium(params, 9.0)
    # the steady solver's terminal power plus the DFIG's and B2B losses is what the shaft gives
    # (the scheduling plant's p_dfig is the shaft draw: it leaves the generator losses out)
    p_shaft = p_e + float(generator_loss_pu(params, p_e, w))
    assert rotor_step(params, w, 9.0, beta, p_shaft, 10.0) == pytest.approx(w, abs=1e-9)
    coarse = rotor_step(params, 1.0, 9.0, 0.0, 0.2, 1.0, n_sub=4)
    fine = rotor_step(params, 1.0, 9.0, 0.0, 0.2, 1.0, n_sub=256)
    assert coarse == pytest.approx(fine, abs=1e-7)


def test_kinetic_energy(params):
    J = params.drivetrain.J_turbine + params.drivetrain.J_gen
    assert float(kinetic_energy_J(params, 1.0)) == pytest.approx(0.5 * J * params.base.omega_m ** 2)


def test_curtail_pitch_holds_the_speed(params):
    w = params.turbine.omega_C
    b = curtail_pitch(params, w, 15.0, 1.0)
    assert 0.0 < b < params.turbine.pitch_max
    assert net_aero_pu(params, w, 15.0, b) == pytest.approx(1.0, abs=1e-7)
    assert curtail_pitch(params, w, 6.0, 0.5) == 0.0


def test_plant_holds_the_speed_limit_with_pitch(params):
    plant = SchedulingPlant(params, 1.0, 1.15)
    for _ in range(5):
        smp = plant.step(0.5, True, 16.0)
    assert smp.omega_pu == pytest.approx(params.turbine.omega_C)
    assert smp.beta_deg > 0.0 and smp.curtailed_pu_s > 0.0


def test_hydrogen_map_is_an_upper_bound_of_the_model(params):
    h2 = hydrogen_map(params, 8)
    p = np.linspace(params.electrolyzer.P_min_frac, 0.855, 777)
    model = h2_rate_kg_s_of_pu(params, p) / h2.h_ref_kg_s
    lines = h2.rate(p)
    assert np.all(lines >= model - 1e-12)
    assert np.max(lines / model - 1.0) == pytest.approx(h2.max_rel_error, rel=1e-2, abs=1e-5)
    assert h2.max_rel_error < 5e-3
    assert np.all(np.diff(h2.slope) < 0)                      # concave
    # rate at rated: eta_F n I M / 2F is about 7 g/s for 1.28 MW
    assert 5e-3 < h2.h_ref_kg_s < 1e-2


def test_availability_table_matches_the_turbine_model(params):
    tab = availability_table(params)
    for v in (6.0, 9.0, 10.35, 11.0):
        w, _, p_e = turbine_equilibrium(params, v)
        # what the closed loop at the droop voltage delivers to the stack from p_e: the
        # planning quadratic (in shaft power) reproduces it within its fit error
        u = float(droop_anchor_pu(params)[1])
        assert tab.p_avail(v) == pytest.approx(p_e - operating_chain_loss_pu(params, p_e, u),
                                               abs=5e-4)
        assert tab.a_max(v) >= p_e - 1e-9                          # an upper bound
        w_lim = min(max(w, params.turbine.omega_B), params.turbine.omega_C)   # clipped
        assert tab.omega_mppt(v) == pytest.approx(w_lim, abs=2e-3)


def test_transcription_updates_only_bounds_and_costs(params):
    pr = SchedulingProblem.from_params(params, 1.0, h2_model="quadratic", ke_weight=None)
    tr = Transcription(pr, 30)
    A0, P0 = tr.A.copy(), tr.P.copy()
    tr.update(0.3, True, 0.95, np.full(30, 9.0))
    tr.update(0.0, False, 0.80, np.linspace(7.0, 12.0, 30))
    assert (tr.A != A0).nnz == 0 and (tr.P != P0).nnz == 0
    with pytest.raises(Exception, match="on_off"):
        SchedulingProblem.from_params(params, 1.0, on_off="maybe")


def test_a_pitch_rate_violation_is_a_speed_above_omega_c(params):
    """The pitch at its reach, short of the steady holding angle, may still keep the speed
    below omega_C within the step (a rotor accelerating into omega_C at 12.7 m/s): no
    violation then. Speed is monotone within a step once the pitch is held, so the flag is
    exactly "the step ends above omega_C"."""
    from swse_opt.scheduling.plant import OMEGA_C_TOL_PU

    c = rotor_constants(params)
    reach = params.turbine.pitch_rate_max
    held_below = 0
    for w0 in np.linspace(1.10, 1.199, 34):
        plant = SchedulingPlant(params, 1.0, float(w0), beta0_deg=0.0)
        s = plant.step(0.535, True, 12.68)
        assert s.pitch_rate_ok == (s.omega_pu <= c.omega_max + OMEGA_C_TOL_PU)
        need = curtail_pitch(params, c.omega_max, 12.68, s.p_dfig_pu)
        if need > reach and s.pitch_rate_ok and s.beta_deg == pytest.approx(reach):
            held_below += 1          # the pitch stopped at its reach and the speed stayed below
    assert held_below > 0


def test_the_lead_pitch_holds_omega_c_through_a_one_second_gust(params):
    """At omega_C, holding pitch at 13.5 m/s, the next second at 18 m/s: from the holding pitch
    the 10 deg reach does not get to the new holding angle and the speed passes omega_C; the
    lead pitch started one second earlier does, and a request 0.05 deg lower does not."""
    from swse_opt.scheduling.plant import initial_pitch, lead_pitch

    c = rotor_constants(params)
    p_ael, v0, v1 = 0.85, 13.5, 18.0
    d = float(SchedulingPlant(params, 1.0, c.omega_max).step(p_ael, True, v0).p_dfig_pu)
    b0 = initial_pitch(params, c.omega_max, v0, d)

    def two_steps(request):
        plant = SchedulingPlant(params, 1.0, c.omega_max, beta0_deg=b0)
        a = plant.step(p_ael, True, v0, request)
        b = plant.step(p_ael, True, v1, plant.beta_deg + params.turbine.pitch_rate_max)
        return a.pitch_rate_ok and b.pitch_rate_ok

    assert not two_steps(0.0)
    lead = lead_pitch(params, 1.0, c.omega_max, b0, p_ael, True, v0, v1, 0.0)
    assert lead > b0 and two_steps(lead) and not two_steps(lead - 0.05)
    # nothing to lead in a steady wind: the request is kept
    assert lead_pitch(params, 1.0, c.omega_max, b0, p_ael, True, v0, v0, 0.0) == 0.0
