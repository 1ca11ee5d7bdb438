"""The ``swse-opt`` command line: argument parsing only; each subcommand calls the library.

Errors a user can cause (bad parameter set, scenario, wind file, option value, output path)
print one line ``swse-opt: error: ...`` and exit with status 2, never a traceback. Every output
path is checked before a run starts; after the run each output is written on its own, so one
that fails does not lose the others (the failures are listed, exit status 1). Ctrl-C during
``simulate`` writes what was simulated, marked incomplete, and exits with status 130.

Structure: one ``cmd_<name>(args)`` and one ``register_<name>(subparsers)`` per subcommand,
listed in :data:`SUBCOMMANDS`; shared option groups (:func:`add_params_option`,
:func:`add_scenario_options`, :func:`add_output_options`) and helpers. A new subcommand::

    def cmd_tune(args) -> int:
        outs = check_outputs(args)                 # every output path, before the work
        result = library_function(...)             # SwseError -> one line, exit 2
        return write_outputs([Output("out", outs.get("out"), lambda path: ...)])

    def register_tune(sub) -> None:
        t = _add_subcommand(sub, "tune", "one-line help", "description", ["swse-opt tune ..."])
        add_params_option(t, "paper-1p5mw")
        add_output_options(t, out="table (.csv or .parquet)", plot=None)
        t.set_defaults(func=cmd_tune)

and add ``register_tune`` to :data:`SUBCOMMANDS`.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

from .errors import SwseError
from .outputs import FIGURE_SUFFIXES, TABLE_SUFFIXES, check_output_path

__all__ = ["main", "build_parser", "SUBCOMMANDS", "check_outputs", "write_outputs",
           "print_error", "add_params_option", "add_scenario_options", "add_output_options",
           "wind_speeds"]

PROG = "swse-opt"


# --------------------------------------------------------------------------- shared helpers

class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Shows defaults (except None/False) and keeps the epilog's line breaks."""

    def _get_help_string(self, action):
        if action.default in (None, False) or action.default is argparse.SUPPRESS:
            return action.help
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line ``swse-opt: error: ...`` (status 2)."""

    def error(self, message):
        sub = self.prog[len(PROG):].strip()
        hint = f" (see {PROG} {sub} --help)" if sub else f" (see {PROG} --help)"
        print_error(f"{message}{hint}")
        raise SystemExit(2)


def _add_subcommand(sub, name: str, help: str, description: str, examples: list[str]):
    """A subparser with the shared formatter, a wrapped description and an examples epilog."""
    import textwrap

    head = "example:" if len(examples) == 1 else "examples:"
    return sub.add_parser(name, help=help, formatter_class=_Formatter,
                          description=textwrap.fill(description, 88),
                          epilog="\n  ".join([head, *examples]))


def print_error(message) -> None:
    """Print ``swse-opt: error: <first line of message>`` to stderr."""
    text = str(message).strip()
    line = text.splitlines()[0] if text else message.__class__.__name__
    print(f"{PROG}: error: {line}", file=sys.stderr)


def wind_speeds(text: str) -> list[float]:
    """argparse type of ``--wind``: a comma list of wind speeds (m/s), e.g. ``9,11,12``."""
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"malformed wind list {text!r}: expected comma-separated speeds in m/s, e.g. 9,11,12 "
            "(a wind CSV file is --wind-file)") from None
    if not vals or any(v < 0 or v != v or v == float("inf") for v in vals):
        raise argparse.ArgumentTypeError(
            f"malformed wind list {text!r}: expected non-negative speeds in m/s, e.g. 9,11,12")
    return vals


def _positive_float(text: str) -> float:
    try:
        val = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (val > 0 and val != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return val


def _case_number(text: str) -> int:
    from .simulation import list_scenarios

    cases = sorted(int(n[4:]) for n in list_scenarios() if n.startswith("case") and n[4:].isdigit())
    if not text.isdigit() or int(text) not in cases:
        raise argparse.ArgumentTypeError(
            f"must be one of {', '.join(map(str, cases))} (a built-in case), got {text!r}; "
            "a scenario name or file is --scenario")
    return int(text)


def add_params_option(p, default: str | None = None) -> None:
    """``--params NAME|FILE``; None: the scenario's own parameter set."""
    p.add_argument("--params", default=default, metavar="NAME|FILE",
                   help="parameter set: built-in name (swse-opt list params) or TOML file"
                   + ("" if default else "; default: the scenario's own"))


def add_scenario_options(p, wind_file_alone: bool = False) -> None:
    """``--scenario NAME|FILE`` / ``--case N`` (one of them required, or ``--wind-file`` alone
    when ``wind_file_alone``) and ``--wind-file FILE`` replacing the scenario's wind."""
    g = p.add_mutually_exclusive_group(required=not wind_file_alone)
    g.add_argument("--case", type=_case_number, metavar="N",
                   help="built-in paper case N (the scenario caseN; swse-opt list cases)")
    g.add_argument("--scenario", metavar="NAME|FILE", help="scenario name or TOML file")
    p.add_argument("--wind-file", metavar="FILE",
                   help="wind CSV (columns t_s, v_mps) replacing the scenario's wind"
                   + (", or on its own" if wind_file_alone else ""))
    p.add_argument("--wind", dest="wind_deprecated", metavar="FILE", help=argparse.SUPPRESS)


def add_output_options(p, out: str | None = "table (.csv or .parquet)",
                       plot: str | None = "figure (.png, .pdf or .svg)",
                       events: str | None = None) -> None:
    """``--out`` / ``--plot`` / ``--events`` with the given help texts (None: not offered)."""
    if out:
        p.add_argument("--out", metavar="FILE", help=out)
    if plot:
        p.add_argument("--plot", metavar="FILE", help=plot)
    if events:
        p.add_argument("--events", metavar="FILE", help=events)


#: Allowed suffixes of each output option.
OUTPUT_KINDS = {"out": TABLE_SUFFIXES, "events": TABLE_SUFFIXES, "plot": FIGURE_SUFFIXES}


def check_outputs(args, kinds: dict | None = None) -> dict:
    """Check every output option of ``args`` (``--out``, ``--events``, ``--plot``) before a run.

    Parameters
    ----------
    args : argparse.Namespace
    kinds : dict, optional
        ``{dest: allowed suffixes}`` replacing or adding to :data:`OUTPUT_KINDS` (e.g.
        ``{"out": (".toml",)}`` for a subcommand that writes a parameter set).

    Returns ``{option: Path}`` of the ones given; raises OutputError (one line) on the first
    that cannot be written. Two options naming the same file are refused too.
    """
    paths = {}
    for key, suffixes in {**OUTPUT_KINDS, **(kinds or {})}.items():
        val = getattr(args, key, None)
        if val:
            paths[key] = check_output_path(val, suffixes, f"--{key}")
    seen = {}
    for key, path in paths.items():
        other = seen.setdefault(path.resolve(), key)
        if other != key:
            from .errors import OutputError

            raise OutputError(f"--{other} and --{key} name the same file {str(path)!r}")
    return paths


@dataclass(frozen=True)
class Output:
    """One output to write: the option that named it, the path, and ``write(path)``."""

    option: str
    path: object
    write: object


def write_outputs(outputs) -> int:
    """Write each :class:`Output` on its own; print ``wrote PATH`` or one error line for each.

    Returns 0 when all were written, else 1 (the failures are listed on stderr).
    """
    failed = []
    for o in outputs:
        if o.path is None:
            continue
        try:
            o.write(o.path)
        except Exception as exc:   # noqa: BLE001 - whatever fails, the other outputs are written
            failed.append(o.option)
            print_error(f"--{o.option} {str(o.path)!r} not written: {exc}")
        else:
            print(f"wrote {o.path}")
    if failed:
        print_error(f"{len(failed)} output(s) failed: {', '.join('--' + f for f in failed)}")
        return 1
    return 0


def _save_figure(fig, dpi: int):
    def write(path):
        fig.savefig(path, dpi=dpi)
    return write


def _scenario_from_args(args):
    """The scenario named by ``--case`` / ``--scenario`` (None if neither), with the wind of
    ``--wind-file`` if given; plus the wind series of ``--wind-file`` alone."""
    from .simulation import load_scenario
    from .wind import load_wind_csv

    wind_file = getattr(args, "wind_file", None)
    old = getattr(args, "wind_deprecated", None)
    if old:
        if wind_file:
            raise SwseError("give the wind CSV once, as --wind-file")
        print(f"{PROG}: warning: '--wind FILE' is deprecated here, use '--wind-file FILE' "
              "(--wind is a list of speeds)", file=sys.stderr)
        wind_file = old
    sc = None
    if args.case is not None:
        sc = load_scenario(f"case{args.case}")
    elif args.scenario is not None:
        sc = load_scenario(args.scenario)
    wind = load_wind_csv(wind_file) if wind_file else None
    if sc is not None and wind is not None:
        sc, wind = sc.with_wind(wind), None
    return sc, wind


def _float_table(df) -> str:
    return df.to_string(index=False, float_format=lambda x: f"{x:.4f}")


# --------------------------------------------------------------------------- curves

def cmd_curves(args) -> int:
    """``swse-opt curves``: operating points and P-U curves."""
    from .params import load_params
    from .steady import operating_points, pu_curves

    outs = check_outputs(args)
    p = load_params(args.params)
    df = operating_points(p, args.wind, mode=args.mode)
    with_cols = ["v_wind_mps", "omega_pu", "p_mppt_pu", "p_dfig_pu", "p_ael_pu", "u_ac_pu",
                 "duty", "beta_deg", "mode", "h2_kg_per_h", "exists"]
    print(f"operating points of {p.name} ({p.source}), powers in pu of {p.P_base / 1e6:g} MW")
    print(_float_table(df[with_cols]))
    for _, row in df.iterrows():
        if row["reason"]:
            print(f"  {row['v_wind_mps']:g} m/s: {row['reason']}")
    todo = [Output("out", outs.get("out"), lambda path: _write_df(df, path))]
    if "plot" in outs:
        from .plotting import plot_pu_curves

        fig = plot_pu_curves(pu_curves(p, args.wind))
        todo.append(Output("plot", outs["plot"], _save_figure(fig, 120)))
    return write_outputs(todo)


def _write_df(df, path):
    from .outputs import write_table

    write_table(df, path)


def register_curves(sub) -> None:
    c = _add_subcommand(
        sub, "curves", "steady operating points and P-U curves",
        "Steady operating points (N- or E-mode) at given wind speeds and the P-U curves of "
        "paper Fig. 5.",
        ["swse-opt curves --params paper-1p5mw --wind 9,11,12 --out curves.csv "
         "--plot curves.png"])
    add_params_option(c, "paper-1p5mw")
    c.add_argument("--wind", type=wind_speeds, required=True, metavar="V1,V2,...",
                   help="wind speeds (m/s), e.g. 9,11,12")
    c.add_argument("--mode", choices=("auto", "N", "E"), default="auto",
                   help="operating mode; auto: the one the supervisor would choose")
    add_output_options(c, out="table of the operating points (.csv or .parquet)",
                       plot="the two P-U panels of paper Fig. 5 (.png, .pdf or .svg)")
    c.set_defaults(func=cmd_curves)


# --------------------------------------------------------------------------- simulate

def _columns_arg(text: str):
    text = text.strip()
    if text in ("default", "all"):
        return text
    cols = [c.strip() for c in text.split(",") if c.strip()]
    if not cols:
        raise argparse.ArgumentTypeError("expected default, all or a comma list of columns")
    return cols


def cmd_simulate(args) -> int:
    """``swse-opt simulate``: one closed-loop run with a printed summary."""
    from .errors import SimulationError
    from .params import load_params
    from .simulation import simulate

    outs = check_outputs(args)
    sc, _ = _scenario_from_args(args)
    p = load_params(args.params if args.params is not None else sc.params)
    if isinstance(args.columns, list):
        _check_columns(p, args.columns)
    try:
        res = simulate(p, sc, t_end=args.t_end, progress=not args.quiet)
    except SimulationError as exc:
        if exc.partial is not None and outs:   # keep what was computed, then the one error
            write_outputs(_simulation_outputs(exc.partial, outs, args))
        raise
    s = res.summary()
    print(f"{sc.name} on {res.params_name}: {s['t_end_s']:g} s simulated in "
          f"{res.wall_time_s:.3f} s" + ("" if res.complete else " (interrupted)"))
    for e in res.events:
        print(f"  {e.t_s:8.3f} s  {e.kind:8s} {e.detail}")
    print(f"  U_ac min/max {s['u_ac_min_pu']:.4f} / {s['u_ac_max_pu']:.4f} pu, f "
          f"{s['f_min_hz']:g}-{s['f_max_hz']:g} Hz, mode changes {s['mode_changes']}, "
          f"tripped: {'yes' if s['tripped'] else 'no'}")
    print(f"  energy DFIG {1e3 * s['e_dfig_mwh']:.3f} kWh, AEL {1e3 * s['e_ael_mwh']:.3f} kWh,"
          f" hydrogen {s['h2_kg']:.4f} kg")
    rc = write_outputs(_simulation_outputs(res, outs, args))
    if not res.complete:
        print(f"{PROG}: interrupted at t = {res.t_s[-1]:.3f} s; the outputs hold the run so "
              "far, marked incomplete", file=sys.stderr)
        return 130
    return rc


def _check_columns(p, columns) -> None:
    """Refuse unknown ``--columns`` names before the run (the names depend on the model)."""
    from .errors import InputError
    from .simulation.closed_loop import build_closed_loop
    from .simulation.result import PANDAS_COLUMNS, SUP_UNITS, unit_column_name
    from .simulation.supervisor import SUP_STATES

    comp = build_closed_loop(p).component
    names = set(PANDAS_COLUMNS)
    names |= {unit_column_name(n, comp.units.get(n, "-")) for n in (*comp.x, *comp.y)}
    names |= {unit_column_name(f"sup_{n}", SUP_UNITS.get(n, "-")) for n in SUP_STATES}
    unknown = [c for c in columns if c not in names]
    if unknown:
        raise InputError(f"--columns: unknown column {unknown[0]!r}; the default ones are "
                         f"{','.join(PANDAS_COLUMNS)} (--columns all lists every one)")


def _simulation_outputs(res, outs: dict, args) -> list:
    todo = [Output("out", outs.get("out"),
                   lambda path: res.to_file(path, columns=args.columns, every=args.every))]

    def write_events(path):
        from .outputs import write_table

        write_table(res.events_to_pandas(), path, res.incomplete_note)
    todo.append(Output("events", outs.get("events"), write_events))
    if "plot" in outs:
        todo.append(Output("plot", outs["plot"], lambda path: _save_figure(res.plot(), 110)(path)))
    return todo


def register_simulate(sub) -> None:
    s = _add_subcommand(
        sub, "simulate", "closed-loop simulation of a case or scenario",
        "Closed-loop simulation of a built-in case or a scenario file, with a printed summary. "
        "Every output path is checked before the run; Ctrl-C writes the outputs of the run so "
        "far, marked incomplete (exit status 130).",
        ["swse-opt simulate --case 4 --out case4.csv --events events.csv --plot case4.png",
         "swse-opt simulate --scenario my_scenario.toml --params my_plant.toml "
         "--wind-file measured.csv --t-end 60 --every 0.1"])
    add_scenario_options(s)
    add_params_option(s)
    s.add_argument("--t-end", type=_positive_float, default=None, metavar="S",
                   help="run length (s); default: the scenario's")
    add_output_options(s, out="trajectory table (.csv or .parquet)",
                       plot="paper-style panel (.png, .pdf or .svg)",
                       events="events table t_s, kind, detail (.csv or .parquet)")
    s.add_argument("--columns", type=_columns_arg, default="default", metavar="all|LIST",
                   help="columns of --out: default (the documented unit-suffixed ones, "
                        "docs/outputs.md), all, or a comma list")
    s.add_argument("--every", type=_positive_float, default=None, metavar="DT",
                   help="write one row per DT seconds (default: every 10 ms sample)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_simulate)


# --------------------------------------------------------------------------- droop-sweep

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
    import pandas as pd

    from .control import droop_sweep
    from .params import load_params

    outs = check_outputs(args)
    p = load_params(args.params)
    frames = []
    for v in args.wind:
        df = droop_sweep(p, args.x, v)
        if "u_ac_pu" not in df:
            raise SwseError(f"no E-mode operating point at {v:g} m/s: {df.note.iloc[0]}")
        print(f"E-mode droop sweep of {p.name} at {v:g} m/s (linearized closed loop)")
        print(_float_table(df))
        frames.append(df.assign(v_wind_mps=v))
    table = pd.concat(frames, ignore_index=True)
    return write_outputs([Output("out", outs.get("out"), lambda path: _write_df(table, path))])


def register_droop_sweep(sub) -> None:
    d = _add_subcommand(
        sub, "droop-sweep", "E-mode damping over the droop parameter x (eq. 18)",
        "Operating point and damping of the linearized E-mode closed loop for each droop "
        "parameter x (eq. 18), at each wind speed.",
        ["swse-opt droop-sweep --params paper-1p5mw-ael60 --wind 12.5 --x 0:0.95:8 "
         "--out sweep.csv"])
    add_params_option(d, "paper-1p5mw-ael60")
    d.add_argument("--x", type=_x_list, default=[0.0, 0.25, 0.5, 0.75, 0.95],
                   metavar="LIST|A:B:N", help="droop parameters, e.g. 0.2,0.5,0.8 or 0:0.9:10")
    d.add_argument("--wind", type=wind_speeds, default=[12.5], metavar="V1,V2,...",
                   help="wind speeds (m/s), high enough for E-mode")
    add_output_options(d, out="table (.csv or .parquet)", plot=None)
    d.set_defaults(func=cmd_droop_sweep)


# --------------------------------------------------------------------------- schedule

def cmd_schedule(args) -> int:
    """``swse-opt schedule``: print the scheduler's summary, write ``--out`` / ``--plot``."""
    from .scheduling.api import schedule, summary_lines

    outs = check_outputs(args)
    sc, wind = _scenario_from_args(args)
    if sc is None and wind is None:
        raise SwseError("give --case N, --scenario NAME|FILE or --wind-file FILE")
    res = schedule(args.params, scenario=sc, wind=wind, method=args.method,
                   horizon_s=args.horizon, dt_s=args.dt, forecast=args.forecast,
                   t_end=args.t_end, in_the_loop=args.in_the_loop,
                   bound=not args.no_bound, progress=not args.quiet)
    for line in summary_lines(res):
        print(line)

    def write_table_out(path):
        df = res.to_pandas() if hasattr(res, "to_pandas") else res.setpoints_to_pandas()
        _write_df(df, path)
    todo = [Output("out", outs.get("out"), write_table_out)]
    if "plot" in outs:
        todo.append(Output("plot", outs["plot"], lambda path: _save_figure(res.plot(), 120)(path)))
    return write_outputs(todo)


def register_schedule(sub) -> None:
    from .scheduling.api import METHODS

    s = _add_subcommand(
        sub, "schedule", "hydrogen scheduling: greedy eq. (16), convex rolling horizon, MILP or "
        "NMPC, against the clairvoyant bound",
        "Run a hydrogen scheduler over the wind of a case, a scenario or a wind CSV and compare "
        "it with the clairvoyant bound.",
        ["swse-opt schedule --case 5 --method convex --out setpoints.csv --plot schedule.png",
         "swse-opt schedule --params paper-1p5mw-ael60 --wind-file measured.csv --method nmpc "
         "--horizon 10 --in-the-loop"])
    add_scenario_options(s, wind_file_alone=True)
    add_params_option(s)
    s.add_argument("--method", choices=METHODS, default="greedy", help="scheduler")
    s.add_argument("--horizon", type=float, default=None, metavar="S",
                   help="look-ahead (s); default: the scheduler's")
    s.add_argument("--dt", type=_positive_float, default=1.0, metavar="S", help="scheduler step (s)")
    s.add_argument("--forecast", choices=("perfect", "persistence"), default="perfect",
                   help="wind forecast the scheduler sees")
    s.add_argument("--t-end", type=_positive_float, default=None, metavar="S",
                   help="run length (s); default: the scenario's or the wind's")
    s.add_argument("--in-the-loop", action="store_true",
                   help="drive the closed-loop simulator instead of the scheduling plant")
    s.add_argument("--no-bound", action="store_true", help="skip the clairvoyant bound")
    add_output_options(s, out="setpoints / trajectory table (.csv or .parquet)",
                       plot="figure of the schedule (.png, .pdf or .svg)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_schedule)


# --------------------------------------------------------------------------- list

def _description(path) -> str:
    import tomllib

    try:
        with open(path, "rb") as fh:
            text = str(tomllib.load(fh).get("description", ""))
    except (OSError, tomllib.TOMLDecodeError):
        return ""
    return " ".join(text.split())


def cmd_list(args) -> int:
    """``swse-opt list params|cases``: the built-in parameter sets or scenarios."""
    from .params import _models_dir, list_param_sets
    from .simulation import list_scenarios

    if args.what == "params":
        names, folder = list_param_sets(), _models_dir()
    else:
        names, folder = list_scenarios(), _models_dir() / "scenarios"
    width = max(len(n) for n in names)
    for n in names:
        desc = _description(folder / f"{n}.toml")
        print(f"{n:<{width}}  {desc[:100] + ('...' if len(desc) > 100 else '')}".rstrip())
    return 0


def register_list(sub) -> None:
    s = _add_subcommand(sub, "list", "list the built-in parameter sets or cases",
                        "List the built-in parameter sets (for --params) or the cases and "
                        "scenarios (for --case / --scenario).",
                        ["swse-opt list params", "swse-opt list cases"])
    s.add_argument("what", choices=("params", "cases"), help="what to list")
    s.set_defaults(func=cmd_list)


# --------------------------------------------------------------------------- parser and main

#: Registration functions of the subcommands, in the order ``--help`` lists them.
SUBCOMMANDS = [register_curves, register_simulate, register_schedule, register_droop_sweep,
               register_list]


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("swse_opt")
    except PackageNotFoundError:  # pragma: no cover - running from an uninstalled checkout
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``swse-opt``."""
    ap = _Parser(prog=PROG, formatter_class=_Formatter,
                 description="Design, tune, simulate and schedule a battery-less wind-to-hydrogen "
                             "microgrid (DFIG wind turbine + alkaline electrolyzer).",
                 epilog="shared options: --params NAME|FILE, --case N, --scenario NAME|FILE, "
                        "--wind V1,V2,... (speeds, m/s),\n--wind-file FILE (CSV t_s, v_mps), "
                        "--out FILE, --plot FILE, --events FILE.\n"
                        f"'{PROG} COMMAND --help' shows each command's options and an example.")
    ap.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    for register in SUBCOMMANDS:
        register(sub)
    return ap


def main(argv=None) -> int:
    """Entry point; returns the process exit status."""
    ap = build_parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error already printed
        return int(exc.code or 0)
    if args.command is None:
        ap.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except (SwseError, OSError) as exc:
        print_error(exc)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
