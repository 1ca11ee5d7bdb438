"""Specific energy of hydrogen (kWh/kg) per load level, next to published alkaline figures."""

from __future__ import annotations

__all__ = ["specific_energy_table", "PUBLISHED"]

#: Published alkaline electrolysis system figures (kWh/kg H2), with their source.
PUBLISHED = {
    "IRENA 2020, Green Hydrogen Cost Reduction, key performance indicators: alkaline system, 2020": (50.0, 78.0),
}


def specific_energy_table(p, loads=(0.1, 0.2, 0.4, 0.6, 0.8, 1.0)):
    """Hydrogen and specific energy at DFIG powers ``loads`` (pu), steady state.

    With ``losses.model = "components"`` the DFIG terminals (the AC bus) are after the DFIG's
    copper and core losses and the B2B converter, and the chain to the stack is taken component
    by component; with ``"paper-fit"`` the terminal power is ``p_dfig`` and the chain is the
    fitted ``c0 + c1 p``.

    Returns
    -------
    pandas.DataFrame
        ``p_dfig_pu, p_terminal_pu, p_stack_pu, h2_kg_per_h, kwh_per_kg_terminal,
        kwh_per_kg_stack, chain_efficiency``.
    """
    import pandas as pd

    from ..components.loss_models import GENERATOR_TERMS, loss_breakdown_w
    from ..components.losses import ael_power_from_dfig_pu
    from ..steady.operating_point import stack_state

    rows = []
    for x in loads:
        if p.losses.model == "components":
            b = loss_breakdown_w(p, x)
            term = float(b["terminal_w"]) / p.P_base
            lost = sum(float(v) for k, v in b.items() if k != "terminal_w")
            gen = sum(float(b[k]) for k in GENERATOR_TERMS)
            stack = x - lost / p.P_base
            assert abs(term - (x - gen / p.P_base)) < 1e-12
        else:
            term, stack = x, float(ael_power_from_dfig_pu(x, p.losses))
        stack = min(stack, p.electrolyzer.P_rated / p.P_base)
        _, _, h2 = stack_state(p, stack)
        rows.append({"p_dfig_pu": x, "p_terminal_pu": term, "p_stack_pu": stack,
                     "h2_kg_per_h": h2,
                     "kwh_per_kg_terminal": term * p.P_base / 1e3 / h2 if h2 > 0 else float("nan"),
                     "kwh_per_kg_stack": stack * p.P_base / 1e3 / h2 if h2 > 0 else float("nan"),
                     "chain_efficiency": stack / term if term > 0 else float("nan")})
    return pd.DataFrame(rows)
