"""Per-unit bases, derived explicitly from SI parameters.

Two power bases exist in this system and are kept apart:

* the **system base** ``P_base`` = DFIG rated active power (1.5 MW): every ``*_pu`` power in
  results, tables and schedules is on this base, as in the paper;
* the **machine base** ``S_n`` (1.5 MW / 0.9 VA in the MATLAB data) on which the machine
  impedances of the MATLAB example are quoted.

Voltages: the AC bus voltage ``U_ac`` is line-to-line RMS and its base is ``U_rated``; the
rectifier-output DC voltage ``u_dc2`` has the base ``dc_per_ac(form) U_rated``
(:func:`swse_opt.components.rectifier.dc_per_ac`: ``pi/sqrt 6`` for the default
``"current-source-fundamental"`` form, U_ac,1 = (sqrt 6/pi) U_dc, eq. 4), so
``u_ac_pu == u_dc2_pu``.
Speeds: ``omega_pu`` is generator mechanical speed over synchronous speed ``2 pi f / p``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["BaseValues", "SQRT_3_2", "SQRT_2_3"]

SQRT_3_2 = math.sqrt(1.5)
SQRT_2_3 = math.sqrt(2.0 / 3.0)


@dataclass(frozen=True)
class BaseValues:
    """Per-unit bases (SI units in the attribute names' docs).

    Attributes
    ----------
    P : float
        System power base (W).
    S_machine : float
        Machine apparent-power base (VA).
    U_ll : float
        AC voltage base, line-to-line RMS (V).
    U_peak_ph : float
        Phase-voltage peak, the amplitude-invariant dq voltage base (V).
    I_peak : float
        Machine current base, peak (A) = 2 S / (3 U_peak_ph).
    Z : float
        Machine impedance base (ohm) = U_ll^2 / S.
    L : float
        Machine inductance base (H) = Z / omega_e.
    omega_e : float
        Electrical angular frequency base (rad/s).
    omega_m : float
        Mechanical (generator shaft) speed base (rad/s) = omega_e / p.
    T : float
        Torque base on the system power base (N m) = P / omega_m.
    U_dc2 : float
        DC base of the rectifier output node (V) = sqrt(3/2) U_ll.
    """

    P: float
    S_machine: float
    U_ll: float
    U_peak_ph: float
    I_peak: float
    Z: float
    L: float
    omega_e: float
    omega_m: float
    T: float
    U_dc2: float

    @classmethod
    def from_nominal(cls, P_W: float, S_VA: float, U_ll_V: float, f_Hz: float,
                     pole_pairs: int, dc_per_ac: float = SQRT_3_2) -> BaseValues:
        """Build the bases from nominal values.

        Parameters
        ----------
        P_W : float
            System power base (W).
        S_VA : float
            Machine apparent power (VA).
        U_ll_V : float
            Line-to-line RMS voltage (V).
        f_Hz : float
            Frequency (Hz).
        pole_pairs : int
            Generator pole pairs.
        dc_per_ac : float, optional
            ``u_dc2 / U_ac`` of the rectifier form (default sqrt(3/2), eq. 3).
        """
        omega_e = 2.0 * math.pi * f_Hz
        u_pk = math.sqrt(2.0 / 3.0) * U_ll_V
        z = U_ll_V ** 2 / S_VA
        omega_m = omega_e / pole_pairs
        return cls(P=P_W, S_machine=S_VA, U_ll=U_ll_V, U_peak_ph=u_pk,
                   I_peak=2.0 * S_VA / (3.0 * u_pk), Z=z, L=z / omega_e, omega_e=omega_e,
                   omega_m=omega_m, T=P_W / omega_m, U_dc2=dc_per_ac * U_ll_V)

    @classmethod
    def from_params(cls, p) -> BaseValues:
        """Bases of a :class:`swse_opt.params.SystemParams` (grid voltage and frequency)."""
        from .components.rectifier import dc_per_ac

        return cls.from_nominal(p.dfig.P_n, p.dfig.S_n, p.grid.U_rated, p.grid.f,
                                p.dfig.pole_pairs, dc_per_ac(p.rectifier.form))

    def inertia_constant(self, J_kgm2: float) -> float:
        """Inertia constant H (s) of an HSS inertia on the system power base."""
        return 0.5 * J_kgm2 * self.omega_m ** 2 / self.P
