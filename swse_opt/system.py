"""Compose symbolic components into one system by signal name.

Every input of a component is connected, in this order of precedence, to

1. the source named in ``connect`` (``{"turbine.omega": "omega_t"}`` or ``{"omega": "omega_t"}``),
2. a state of another component with the same name,
3. an output of another component with the same name,
4. otherwise it stays an external input of the composed system (components sharing an
   unconnected input name share that external input).

Outputs that depend on other components' outputs are substituted until none is left; a cycle of
outputs (an algebraic loop) is an error: break it with an algebraic variable ``z``.
"""

from __future__ import annotations

import casadi as ca

from .components.base import Component

__all__ = ["compose"]


def compose(name: str, components, connect: dict | None = None) -> Component:
    """Connect ``components`` by signal name into one :class:`Component`.

    Parameters
    ----------
    name : str
        Name of the composed system.
    components : sequence of Component
        Parts; state, algebraic-variable and output names must be unique across them.
    connect : dict, optional
        Explicit connections ``"comp.input"`` or ``"input"`` -> source signal name.

    Returns
    -------
    Component
        States, algebraic variables and outputs of all parts (outputs keep their names), the
        remaining external inputs, and units/labels merged.

    Raises
    ------
    ValueError
        On duplicate names, unknown explicit sources or an algebraic loop.
    """
    connect = dict(connect or {})
    states, algs, outs, units, labels = {}, {}, {}, {}, {}
    owner = {}
    for c in components:
        for kind, table in (("state", states), ("algebraic variable", algs), ("output", outs)):
            names = {"state": c.x, "algebraic variable": c.z, "output": tuple(c.y)}[kind]
            for n in names:
                if n in states or n in algs or n in outs:
                    raise ValueError(f"{name}: {kind} {n!r} of {c.name} is already defined by "
                                     f"{owner[n]}")
                table[n] = c.y[n] if kind == "output" else c.sym[n]
                owner[n] = c.name
        units.update(c.units)
        labels.update(c.labels)

    ext: dict[str, ca.SX] = {}
    syms, tgts = [], []
    for c in components:
        for n in c.u:
            src = connect.get(f"{c.name}.{n}", connect.get(n, n))
            explicit = src != n
            if src in states:
                tgt = states[src]
            elif src in algs:
                tgt = algs[src]
            elif src in outs and owner[src] != c.name:
                tgt = outs[src]
            elif explicit:
                raise ValueError(f"{name}: connection {c.name}.{n} -> {src!r}: no such signal")
            else:
                if n not in ext:
                    ext[n] = ca.SX.sym(n)
                tgt = ext[n]
            syms.append(c.sym[n])
            tgts.append(tgt)

    sym_v = ca.vertcat(*syms) if syms else ca.SX(0, 1)
    tgt_v = ca.vertcat(*tgts) if tgts else ca.SX(0, 1)
    for _ in range(len(components) + 2):
        if not syms or not ca.depends_on(tgt_v, sym_v):
            break
        tgt_v = ca.substitute(tgt_v, sym_v, tgt_v)
    else:
        raise ValueError(f"{name}: algebraic loop between component outputs")

    def sub(e):
        return ca.substitute(e, sym_v, tgt_v) if syms else e

    ode = {}
    for c in components:
        for n in c.x:
            ode[n] = sub(c.ode[n])
    alg = tuple(sub(a) for c in components for a in c.alg)
    y = {n: sub(e) for n, e in outs.items()}
    sym = {**states, **ext, **algs}
    return Component(name=name, x=tuple(states), u=tuple(ext), z=tuple(algs), sym=sym, ode=ode,
                     alg=alg, y=y, units=units, labels=labels)
