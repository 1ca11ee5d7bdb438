"""The ``swse-opt`` command line: argument parsing only; each subcommand calls the library.

Errors a user can cause (bad parameter set, scenario, wind file, option value) print one line
``swse-opt: error: ...`` and exit with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys

from .errors import SwseError

__all__ = ["main", "build_parser"]


def _wind_list(text: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"malformed wind list {text!r}: expected comma-separated speeds in m/s, e.g. 9,11,12"
        ) from None
    if not vals or any(v < 0 or v != v for v in vals):
        raise argparse.ArgumentTypeError(
            f"malformed wind list {text!r}: expected non-negative speeds in m/s, e.g. 9,11,12")
    return vals


def cmd_curves(args) -> int:
    """``swse-opt curves``: operating points and P-U curves."""
    from .params import load_params
    from .steady import operating_points, pu_curves

    p = load_params(args.params)
    df = operating_points(p, args.wind, mode=args.mode)
    with_cols = ["v_wind_mps", "omega_pu", "p_mppt_pu", "p_dfig_pu", "p_ael_pu", "u_ac_pu",
                 "duty", "beta_deg", "mode", "h2_kg_per_h", "exists"]
    print(f"operating points of {p.name} ({p.source}), powers in pu of {p.P_base / 1e6:g} MW")
    print(df[with_cols].to_string(index=False, float_format=lambda x: f"{x:.4f}"))
    for _, row in df.iterrows():
        if row["reason"]:
            print(f"  {row['v_wind_mps']:g} m/s: {row['reason']}")
    if args.out:
        df.to_csv(args.out, index=False)
        print(f"wrote {args.out}")
    if args.plot:
        from .plotting import plot_pu_curves

        plot_pu_curves(pu_curves(p, args.wind)).savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")
    return 0


def cmd_simulate(args) -> int:
    """``swse-opt simulate``: one closed-loop run with a printed summary."""
    from .simulation import load_scenario, simulate
    from .wind import load_wind_csv

    if args.case is not None:
        if args.case not in range(1, 6):
            raise SwseError(f"--case must be 1..5, got {args.case}")
        sc = load_scenario(f"case{args.case}")
    else:
        sc = load_scenario(args.scenario)
    if args.wind:
        sc = sc.with_wind(load_wind_csv(args.wind))
    if args.t_end is not None and args.t_end <= 0:
        raise SwseError(f"--t-end must be positive, got {args.t_end}")
    try:
        res = simulate(args.params, sc, t_end=args.t_end, progress=not args.quiet)
    except ValueError as exc:
        raise SwseError(str(exc)) from None
    s = res.summary()
    print(f"{sc.name} on {res.params_name}: {s['t_end_s']:g} s simulated in "
          f"{res.wall_time_s:.3f} s")
    for e in res.events:
        print(f"  {e.t_s:8.3f} s  {e.kind:8s} {e.detail}")
    print(f"  U_ac min/max {s['u_ac_min_pu']:.4f} / {s['u_ac_max_pu']:.4f} pu, f "
          f"{s['f_min_hz']:g}-{s['f_max_hz']:g} Hz, mode changes {s['mode_changes']}, "
          f"tripped: {'yes' if s['tripped'] else 'no'}")
    print(f"  energy DFIG {1e3 * s['e_dfig_mwh']:.3f} kWh, AEL {1e3 * s['e_ael_mwh']:.3f} kWh,"
          f" hydrogen {s['h2_kg']:.4f} kg")
    if args.out:
        res.to_csv(args.out)
        print(f"wrote {args.out}")
    if args.events:
        res.events_to_pandas().to_csv(args.events, index=False)
        print(f"wrote {args.events}")
    if args.plot:
        res.plot().savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")
    return 0


def _x_list(text: str) -> list[float]:
    """``0.2,0.5,0.8`` or ``start:stop:count`` (inclusive)."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            import numpy as np

            vals = np.linspace(float(a), float(b), int(n)).tolist()
        else:
            vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"malformed droop list {text!r}: expected 0.2,0.5,0.8 or start:stop:count") from None
    if not vals:
        raise argparse.ArgumentTypeError(f"malformed droop list {text!r}: no values")
    return vals


def cmd_droop_sweep(args) -> int:
    """``swse-opt droop-sweep``: E-mode damping over the eq. (18) droop parameter."""
    from .control import droop_sweep
    from .params import load_params

    p = load_params(args.params)
    df = droop_sweep(p, args.x, args.wind)
    if "u_ac_pu" not in df:
        raise SwseError(f"no E-mode operating point at {args.wind:g} m/s: {df.note.iloc[0]}")
    print(f"E-mode droop sweep of {p.name} at {args.wind:g} m/s (linearized closed loop)")
    print(df.to_string(index=False, float_format=lambda x: f"{x:.4f}"))
    if args.out:
        df.to_csv(args.out, index=False)
        print(f"wrote {args.out}")
    return 0


def cmd_fit_turbine(args) -> int:
    """``swse-opt fit-turbine``: fit the turbine to a power curve, write an extends override."""
    from .turbine import fit_power_curve, load_power_curve_csv, oedb_power_curve, write_override

    if args.oedb:
        curve = oedb_power_curve(args.oedb)
    else:
        curve = load_power_curve_csv(args.power_curve, rated_w=args.rated_kw and args.rated_kw * 1e3,
                                     rotor_diameter_m=args.diameter)
    fit = fit_power_curve(curve, base=args.params, cp_source=args.cp,
                          turbulence_intensity=args.ti, efficiency=args.efficiency)
    v = fit.values
    print(f"{curve.name}: RMSE {fit.rmse_pct:.2f} % of rated (TI {args.ti:g}), "
          f"{fit.rmse_steady_pct:.2f} % steady, {fit.v_mps[0]:g}-{fit.v_mps[-1]:g} m/s")
    print(f"  R {v['R_m']:.2f} m, gear ratio {v['gear_ratio']:.3f}, rotor "
          f"{v['rotor_rpm_min']:.1f}-{v['rotor_rpm_max']:.1f} rpm, tip speed "
          f"{v['tip_speed_mps']:.1f} m/s, Cp scale {v['cp_scale']:.3f}")
    write_override(fit, args.out)
    print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``swse-opt``."""
    ap = argparse.ArgumentParser(prog="swse-opt", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)

    c = sub.add_parser("curves", help="steady operating points and P-U curves")
    c.add_argument("--params", default="paper-1p5mw", help="parameter set name or TOML file")
    c.add_argument("--wind", type=_wind_list, required=True, help="wind speeds, e.g. 9,11,12")
    c.add_argument("--mode", choices=("auto", "N", "E"), default="auto")
    c.add_argument("--out", help="CSV file for the table")
    c.add_argument("--plot", help="PNG file for the two P-U panels (paper Fig. 5)")
    c.set_defaults(func=cmd_curves)

    s = sub.add_parser("simulate", help="closed-loop simulation of a case or scenario")
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--case", type=int, help="paper case study 1..5")
    g.add_argument("--scenario", help="scenario name or TOML file")
    s.add_argument("--params", default=None, help="override the scenario's parameter set")
    s.add_argument("--wind", help="measured wind CSV (t_s, v_mps) replacing the scenario's")
    s.add_argument("--t-end", type=float, default=None, help="run length (s)")
    s.add_argument("--out", help="CSV of the trajectory")
    s.add_argument("--events", help="CSV of the events (t_s, kind, detail)")
    s.add_argument("--plot", help="PNG of the paper-style panel")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_simulate)

    d = sub.add_parser("droop-sweep", help="E-mode damping over the droop parameter x (eq. 18)")
    d.add_argument("--params", default="paper-1p5mw-ael60", help="parameter set name or TOML file")
    d.add_argument("--x", type=_x_list, default=[0.0, 0.25, 0.5, 0.75, 0.95],
                   help="droop parameters, e.g. 0.2,0.5,0.8 or 0:0.9:10")
    d.add_argument("--wind", type=float, default=12.5, help="wind speed (m/s), E-mode")
    d.add_argument("--out", help="CSV file for the table")
    d.set_defaults(func=cmd_droop_sweep)

    ft = sub.add_parser("fit-turbine", help="fit the turbine to a manufacturer's power curve")
    src = ft.add_mutually_exclusive_group(required=True)
    src.add_argument("--power-curve", help="CSV: wind_speed_mps,power_kw (or power_w/power_mw)")
    src.add_argument("--oedb", help="turbine type in windpowerlib's OpenEnergy database, "
                                    "e.g. E-82/2000 (pip install \"swse_opt[data]\")")
    ft.add_argument("--out", required=True, help="TOML file for the extends override")
    ft.add_argument("--params", default="paper-1p5mw", help="base parameter set name or TOML file")
    ft.add_argument("--cp", choices=("scale", "table"), default="scale", help="Cp scale or table")
    ft.add_argument("--diameter", type=float, help="rotor diameter (m) of a CSV curve")
    ft.add_argument("--rated-kw", type=float, help="rated power (kW) of a CSV curve")
    ft.add_argument("--ti", type=float, default=0.10, help="turbulence intensity of the curve")
    ft.add_argument("--efficiency", type=float, default=1.0,
                    help="drive-train x generator efficiency multiplying Cp")
    ft.set_defaults(func=cmd_fit_turbine)

    try:
        from .scheduling.cli import add_schedule_parser
    except ImportError:  # pragma: no cover - scheduling extras missing
        pass
    else:
        add_schedule_parser(sub)
    return ap


def main(argv=None) -> int:
    """Entry point; returns the process exit status."""
    ap = build_parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its one-line usage error
        return int(exc.code or 0)
    try:
        return int(args.func(args) or 0)
    except (SwseError, OSError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        print(f"swse-opt: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("swse-opt: interrupted", file=sys.stderr)
        return 130
