"""The ``swse-opt`` command line: argument parsing only; each subcommand calls the library.

Errors a user can cause (bad parameter set, scenario, wind file, option value, output path)
print one line ``swse-opt: error: ...`` and exit with status 2, never a traceback. Every output
path is checked before a run starts; after the run each output is written on its own, so one
that fails does not lose the others (the failures are listed, exit status 1). Outputs are
written atomically, locked against a second writer and never one of the inputs
(:mod:`swse_opt.safe_io`). Ctrl-C anywhere exits with status 130 after writing what was
completed, marked incomplete; nothing computed under the interrupt is written (docs/outputs.md).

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
import contextlib
import math
import sys
from dataclasses import dataclass

from .errors import SwseError
from .outputs import FIGURE_SUFFIXES, TABLE_SUFFIXES, check_output_path
from .power_curve_score import fit_report_lines
from .safe_io import (
    atomic_path,
    check_memory,
    defer_interrupts,
    hold_lock,
    interrupt_guard,
    refuse_inputs,
    release_locks,
)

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
    items = text.split(",")
    if text.strip() and any(not x.strip() for x in items):
        raise argparse.ArgumentTypeError(
            f"malformed wind list {text!r}: empty item; expected comma-separated speeds in m/s, "
            "e.g. 9,11,12")
    try:
        vals = [float(x) for x in items if x.strip()]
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


#: Options whose value may be an input file an output must not overwrite.
INPUT_OPTIONS = ("wind_file", "wind_deprecated", "params", "scenario", "power_curve")


def check_outputs(args, kinds: dict | None = None, lock: bool = True) -> dict:
    """Check every output option of ``args`` (``--out``, ``--events``, ``--plot``) before a run.

    Parameters
    ----------
    args : argparse.Namespace
    kinds : dict, optional
        ``{dest: allowed suffixes}`` replacing or adding to :data:`OUTPUT_KINDS` (e.g.
        ``{"out": (".toml",)}`` for a subcommand that writes a parameter set).
    lock : bool
        Take each output's lock file (:func:`swse_opt.safe_io.hold_lock`, released when
        :func:`main` returns), so a second run writing the same file is refused.

    Returns ``{option: Path}`` of the ones given; raises OutputError (one line) on the first
    that cannot be written. Two options naming the same file, an output that is one of the
    input files (:data:`INPUT_OPTIONS`) and an output another live process is writing are
    refused too.
    """
    from .errors import OutputError

    paths = {}
    for key, suffixes in {**OUTPUT_KINDS, **(kinds or {})}.items():
        val = getattr(args, key, None)
        if val:
            paths[key.replace("_", "-")] = check_output_path(val, suffixes,
                                                             f"--{key.replace('_', '-')}")
    seen = {}
    for key, path in paths.items():
        other = seen.setdefault(path.resolve(), key)
        if other != key:
            raise OutputError(f"--{other} and --{key} name the same file {str(path)!r}")
    refuse_inputs(paths, {"--" + k.replace("_", "-"): getattr(args, k, None)
                          for k in INPUT_OPTIONS})
    if lock:
        for key, path in paths.items():
            hold_lock(path, f"--{key}")
    return paths


@dataclass(frozen=True)
class Output:
    """One output to write: the option that named it, the path, and ``write(path)``."""

    option: str
    path: object
    write: object


def write_outputs(outputs) -> int:
    """Write each :class:`Output` on its own; print ``wrote PATH`` or one error line for each.

    A first Ctrl-C while writing lets the outputs finish (each is written whole, atomically);
    a second one stops, leaving the unfinished ones as they were before the run.

    Returns 0 when all were written, 130 after a Ctrl-C while writing, else 1 (the failures
    are listed on stderr).
    """

    failed = []
    with defer_interrupts() as pressed:
        for o in outputs:
            if o.path is None:
                continue
            try:
                o.write(o.path)
            except Exception as exc:   # noqa: BLE001 - whatever fails, the others are written
                failed.append(o.option)
                print_error(f"--{o.option} {str(o.path)!r} not written: {exc}")
            else:
                print(f"wrote {o.path}")
        if pressed():
            print(f"{PROG}: interrupted while writing; the outputs written are whole",
                  file=sys.stderr)
    if failed:
        print_error(f"{len(failed)} output(s) failed: {', '.join('--' + f for f in failed)}")
        return 1
    return 130 if pressed() else 0


def _save_figure(fig, dpi: int):
    def write(path):

        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi)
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


def _g_table(df) -> str:
    """Like :func:`_float_table` with 4 significant digits (gains span 1e-5 .. 1e3)."""
    return df.to_string(index=False, float_format=lambda x: f"{x:.4g}")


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
    from .simulation.run import build_stepper

    outs = check_outputs(args)
    sc, _ = _scenario_from_args(args)
    _refuse_scenario_wind(outs, sc)
    p = load_params(args.params if args.params is not None else sc.params)
    if isinstance(args.columns, list):
        _check_columns(p, args.columns)
    streamed = _streamed(outs)
    if args.resume:
        _check_resumable(outs, streamed)
    st = build_stepper(p, args.fidelity)
    _check_simulation_cost(args, p, st, args.t_end if args.t_end is not None else sc.t_end,
                           streamed)
    if streamed:
        return _simulate_streamed(args, p, sc, st, outs)
    try:
        res = simulate(p, sc, fidelity=args.fidelity, t_end=args.t_end, progress=not args.quiet,
                       stepper=st)
    except SimulationError as exc:
        if exc.partial is not None and outs:   # keep what was computed, then the one error
            write_outputs(_simulation_outputs(exc.partial, outs, args))
        raise
    _print_run(sc.name, res.params_name, res.summary(), res.wall_time_s, res.complete,
               res.events)
    rc = write_outputs(_simulation_outputs(res, outs, args))
    return _interrupted_status(res.complete, res.t_s[-1], rc)


def _interrupted_status(complete: bool, t_last: float, rc: int) -> int:
    if complete:
        return rc
    print(f"{PROG}: interrupted at t = {t_last:.3f} s; the outputs hold the run so far, marked "
          "incomplete", file=sys.stderr)
    return 130


def _print_run(name, params_name, s: dict, wall_s: float, complete: bool, events) -> None:
    """The printed summary of a simulation (:meth:`SimulationResult.summary` numbers)."""
    print(f"{name} on {params_name}: {s['t_end_s']:g} s simulated in {wall_s:.3f} s"
          + ("" if complete else " (interrupted)"))
    for e in events:
        print(f"  {e.t_s:8.3f} s  {e.kind:8s} {e.detail}")
    print(f"  U_ac min/max {s['u_ac_min_pu']:.4f} / {s['u_ac_max_pu']:.4f} pu, f "
          f"{s['f_min_hz']:g}-{s['f_max_hz']:g} Hz, mode changes {s['mode_changes']}, "
          f"tripped: {'yes' if s['tripped'] else 'no'}")
    print(f"  energy DFIG {1e3 * s['e_dfig_mwh']:.3f} kWh, AEL {1e3 * s['e_ael_mwh']:.3f} kWh,"
          f" hydrogen {s['h2_kg']:.4f} kg")


def _streamed(outs: dict) -> bool:
    """Whether ``simulate`` streams its ``--out``: a CSV table and no ``--plot`` (a figure
    needs the whole trajectory in memory)."""
    out = outs.get("out")
    return out is not None and out.suffix.lower() == ".csv" and "plot" not in outs


def _simulate_streamed(args, p, sc, st, outs: dict) -> int:
    """``simulate`` with ``--out`` written window by window while the run goes on
    (:func:`swse_opt.simulation.run.simulate_windows`): bounded memory, the rows equal to
    those of the in-memory run."""
    import numpy as np

    from .errors import SimulationError
    from .outputs import CsvStream, write_table
    from .simulation.run import RunState, simulate_windows

    dt = p.supervisor.sample
    t_end = float(args.t_end if args.t_end is not None else sc.t_end)
    keep = None
    if args.every is not None and args.every > dt * (1 + 1e-9):   # as decimation_index
        t_all = np.arange(int(round(t_end / dt)) + 1) * dt
        marks = np.arange(0.0, t_all[-1] + 1e-9 * args.every, args.every)
        keep = np.unique(np.searchsorted(t_all, marks - 1e-9 * args.every))
        del t_all
    state_file, options = _state_file(outs["out"]), {"columns": args.columns,
                                                     "every": args.every, "t_end": t_end}
    start = RunState.load(state_file, options) if args.resume else None
    table = CsvStream(outs["out"], "--out", resume=start is not None)
    if start is not None:
        t_k = start.k * dt
        if not t_k - (args.every or 0.0) - 1e-9 * dt < table.last_t <= t_k + 1e-9 * dt:
            table.abort()
            raise SwseError(f"--out {str(outs['out'])!r} ends at t = {table.last_t:g} s but "
                            f"its saved state {state_file.name} is at t = {t_k:g} s (the table "
                            "was changed since); rerun without --resume")
        print(f"continuing {outs['out']} from t = {t_k:g} s")

    def sink(res, first):
        df = res.to_pandas(columns=args.columns)
        if keep is not None:
            df = df[np.isin(np.rint(res.t_s / dt).astype(np.int64), keep)]
        table.write(df)

    def finish(note, events, state=None):
        """Rename the table (and write the events); save the run's state beside it when it
        was interrupted (``--resume`` continues from there), else drop a stale one."""
        with defer_interrupts():
            table.finish(note)
            if state is not None:
                state.save(state_file, options)
            else:
                state_file.unlink(missing_ok=True)
            print(f"wrote {outs['out']}")
            if "events" in outs:
                import pandas as pd

                write_table(pd.DataFrame([(e.t_s, e.kind, e.detail) for e in events],
                                         columns=["t_s", "kind", "detail"]),
                            outs["events"], note, "--events")
                print(f"wrote {outs['events']}")

    try:
        run = simulate_windows(p, sc, sink, fidelity=args.fidelity, t_end=args.t_end,
                               progress=not args.quiet, stepper=st, start=start)
    except SimulationError as exc:   # keep what was computed, then the one error
        finish(exc.partial.incomplete_note, exc.streamed.events)
        raise
    except BaseException:
        table.abort()
        raise
    _print_run(sc.name, p.name, run.summary, run.wall_time_s, run.last.complete, run.events)
    finish(run.last.incomplete_note, run.events, None if run.last.complete else run.state)
    if not run.last.complete and run.state is not None:
        print(f"{PROG}: the run's state at t = {run.state.k * dt:g} s is in {state_file}; "
              "rerun the same command with --resume to continue it", file=sys.stderr)
    return _interrupted_status(run.last.complete, run.summary["t_end_s"], 0)


def _state_file(out):
    """The saved state of an interrupted streamed ``simulate --out`` (``<out>.state.json``)."""
    return out.with_name(out.name + ".state.json")


def _check_resumable(outs: dict, streamed: bool) -> None:
    """Refuse ``simulate --resume`` (one line, before the run) unless ``--out`` is a streamed
    CSV left by an interrupted run."""
    if not streamed:
        raise SwseError("--resume continues a streamed --out FILE.csv (without --plot): only "
                        "that run saves its exact state as it goes (a Parquet table or a "
                        "figure is written whole at the end)")
    out = outs["out"]
    if not out.is_file():
        raise SwseError(f"--resume: --out {str(out)!r} does not exist; nothing to continue")
    with open(out) as fh:
        if not fh.readline().startswith("# incomplete: interrupted"):
            raise SwseError(f"--resume: --out {str(out)!r} is not the output of an interrupted "
                            "run (no '# incomplete: interrupted' first line); nothing to "
                            "continue")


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


def _refuse_scenario_wind(outs: dict, sc) -> None:
    """Refuse an output that is the wind file a scenario reads (``[wind] file = ...``)."""

    src = getattr(getattr(sc, "wind", None), "source", None)
    if src:
        refuse_inputs(outs, {f"wind file of scenario {sc.name!r}": src})


def _check_simulation_cost(args, p, st, t_end: float, streamed: bool = False) -> None:
    """Refuse ``--every`` below the supervisory sample and a run whose trajectory (every state,
    output and supervisor state of each sample, 8 bytes each) plus its ``--out`` table would
    not fit in the memory available, before the run; a streamed run holds one window."""
    from .errors import InputError
    from .simulation.result import PANDAS_COLUMNS
    from .simulation.supervisor import SUP_STATES

    dt = p.supervisor.sample
    if args.every is not None and args.every < dt * (1 - 1e-9):
        raise InputError(f"--every {args.every:g} s is below the supervisory sample {dt:g} s "
                         f"(one row per sample is the most there is); give --every >= {dt:g} "
                         "or leave it out")
    comp = st.model.component
    n = int(round(float(t_end) / dt)) + 1
    width = len(comp.x) + len(comp.y) + len(SUP_STATES)
    cols = (width if args.columns == "all" else
            len(args.columns) + 1 if isinstance(args.columns, list) else len(PANDAS_COLUMNS))
    rows = n if args.every is None else int(float(t_end) / max(args.every, dt)) + 1
    if streamed:
        from .simulation.run import STREAM_WINDOW

        n = rows = min(n, STREAM_WINDOW + 1)
    need = 8.0 * (n * width + (rows * cols if args.out else 0))
    check_memory(need, f"--t-end {t_end:g} s ({n} samples x {width} signals"
                 + (f", an --out table of {rows} rows x {cols} columns" if args.out else "")
                 + ")", "give a shorter --t-end, or split the run")


def _simulation_outputs(res, outs: dict, args) -> list:
    from .outputs import write_table

    progress = not getattr(args, "quiet", True)
    todo = [Output("out", outs.get("out"), lambda path: write_table(
        res.to_pandas(columns=args.columns, every=args.every), path, res.incomplete_note,
        "--out", progress=progress))]
    todo.append(Output("events", outs.get("events"), lambda path: write_table(
        res.events_to_pandas(), path, res.incomplete_note, "--events")))
    if "plot" in outs:
        todo.append(Output("plot", outs["plot"], lambda path: _save_figure(res.plot(), 110)(path)))
    return todo


def _add_fidelity(parser, what: str = "") -> None:
    parser.add_argument("--fidelity", choices=("reduced", "full"), default="reduced",
                        help=what + "reduced (electromechanical) or full (averaged electrical: "
                             "DFIG dq, B2B converter, PLL, bus)")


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
    s.add_argument("--resume", action="store_true",
                   help="continue the --out FILE.csv of an interrupted run (same command) from "
                        "its last sample, with the exact state saved in FILE.csv.state.json")
    _add_fidelity(s)
    s.set_defaults(func=cmd_simulate)


# --------------------------------------------------------------------------- droop-sweep

MAX_GRID_POINTS = 10_000
"""Most points of a ``start:stop:count`` list (each costs a steady solve, a linearization and,
with ``--verify``, a simulated transition: seconds)."""


def _x_list(text: str) -> list[float]:
    """``0.2,0.5,0.8`` or ``start:stop:count`` (inclusive)."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            import numpy as np

            if not 1 <= int(n) <= MAX_GRID_POINTS:   # each point costs seconds of solving
                raise argparse.ArgumentTypeError(
                    f"{text!r}: count {int(n)} must be 1 to {MAX_GRID_POINTS}")
            vals = np.linspace(float(a), float(b), int(n)).tolist()
        else:
            vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"malformed droop list {text!r}: expected 0.2,0.5,0.8 or start:stop:count") from None
    if not vals:
        raise argparse.ArgumentTypeError(f"malformed droop list {text!r}: no values")
    return vals


def _x_droop_list(text: str) -> list[float]:
    """argparse type of ``--x``: droop parameters, each in [0, 1) (eq. 18)."""
    vals = _x_list(text)
    bad = [v for v in vals if not (0.0 <= v < 1.0)]
    if bad:
        raise argparse.ArgumentTypeError(f"droop x = {bad[0]:g} is outside [0, 1) (eq. 18)")
    return vals


def cmd_droop_sweep(args) -> int:
    """``swse-opt droop-sweep``: droop design over x x wind x electrolyzer reference."""
    from .control import droop_sweep_grid, feasible_band, make_executor, plot_sweep
    from .params import load_params

    outs = check_outputs(args, {"out": (".csv",)})
    out, plot = outs.get("out"), outs.get("plot")
    if args.resume and out is None:
        raise SwseError("--resume needs --out FILE.csv (the rows to skip are read from it)")
    p = load_params(args.params)
    kind = args.executor or ("local" if args.jobs == 1 else "processes")
    ex, close = make_executor(kind, args.jobs, args.scheduler)
    try:
        res = droop_sweep_grid(p, args.x, args.wind, args.ael_ref, simulate=args.verify,
                               executor=ex, out=out, resume=args.resume,
                               progress=not args.quiet)
    except KeyboardInterrupt:
        if out is not None:
            print(f"{PROG}: interrupted: the rows done are in {out}; rerun with --resume",
                  file=sys.stderr)
        raise
    finally:
        close()
    df = res.table
    cols = ["x", "v_wind_mps", "ael_ref", "u_ac_pu", "certified", "zeta_min", "stable"]
    if args.verify:
        cols += ["u_ac_peak_pu", "settling_s", "curtailed_kwh", "tripped"]
    print(f"droop design of {p.name}: {len(df)} rows ({res.n_new} computed, {res.n_skipped} "
          f"from {out}) in {res.wall_s:.2f} s" if res.n_skipped else
          f"droop design of {p.name}: {len(df)} rows in {res.wall_s:.2f} s")
    print(_float_table(df[cols]))
    for r in df.itertuples():
        if r.reason and r.reason != "transition simulated for ael_ref = 1 only":
            print(f"  x = {r.x:g}, {r.v_wind_mps:g} m/s, ref {r.ael_ref:g}: {r.reason}")
    print("feasible x per wind:")
    print(_float_table(feasible_band(df)))
    outs = [Output("plot", plot, lambda path: plot_sweep(
        df, p.grid.U_max / p.grid.U_rated).savefig(path, dpi=110))]
    if out is not None:
        print(f"wrote {out}")
    return write_outputs(outs)


def register_droop_sweep(sub) -> None:
    d = _add_subcommand(
        sub, "droop-sweep", "droop design over x, wind and electrolyzer reference (eq. 18)",
        "For each droop parameter x (eq. 18), wind speed and electrolyzer reference: the "
        "steady E-mode point with a certificate that U_ac lies in [U_rated, U_max] (or the "
        "reason not), the damping of the linearized closed loop and, with --verify, a "
        "simulated N->E transition (peak U_ac, settling, curtailed energy, trip). Rows are "
        "written to --out as they finish (the file rewritten whole, atomically, marked '# "
        "incomplete' until the grid is done); --resume skips those already there (refused when "
        "they were computed under other settings, recorded in OUT.settings.json); Ctrl-C "
        "keeps them and writes no row computed under it.",
        ["swse-opt droop-sweep --params paper-1p5mw-ael60 --x 0:0.95:21 --wind 11,12,14 "
         "--verify --jobs 2 --out sweep.csv --plot sweep.png",
         "swse-opt droop-sweep --x 0:0.95:21 --wind 11,12,14 --verify --executor dask "
         "--scheduler tcp://127.0.0.1:8786 --out sweep.csv --resume"])
    add_params_option(d, "paper-1p5mw-ael60")
    d.add_argument("--x", type=_x_droop_list, default=[0.0, 0.25, 0.5, 0.75, 0.95],
                   metavar="LIST|A:B:N", help="droop parameters in [0, 1), e.g. 0.2,0.5,0.8 "
                   "or 0:0.95:21")
    d.add_argument("--wind", type=wind_speeds, default=[12.5], metavar="V1,V2,...",
                   help="wind speeds (m/s), high enough for E-mode")
    d.add_argument("--ael-ref", type=_x_list, default=[1.0], metavar="LIST",
                   help="E-mode electrolyzer references, fractions of its rating in (0, 1]")
    d.add_argument("--verify", action="store_true",
                   help="simulate the N->E transition of each row (nonlinear closed loop)")
    d.add_argument("--jobs", type=int, default=1, metavar="N", help="parallel workers")
    d.add_argument("--executor", choices=("local", "processes", "dask"), default=None,
                   help="where rows run (default: local for --jobs 1, else processes)")
    d.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="Dask scheduler address (--executor dask; default: a local cluster)")
    d.add_argument("--resume", action="store_true", help="skip rows already in --out")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    add_output_options(d, out="table (.csv, written row by row)",
                       plot="figure (.png, .pdf or .svg)")
    d.set_defaults(func=cmd_droop_sweep)


# --------------------------------------------------------------------------- tune

def cmd_tune(args) -> int:
    """``swse-opt tune``: tune every PI loop, optionally verify, write the gains."""
    from .control import parse_targets, tune, verify

    outs = check_outputs(args, {"out": (".toml",), "verify_plot": FIGURE_SUFFIXES})
    out, plot, vplot = outs.get("out"), outs.get("plot"), outs.get("verify-plot")
    res = tune(args.params, fidelity=args.fidelity, targets=parse_targets(args.target),
               schedule_winds=args.wind)
    print(f"PI tuning of {res.base.name} ({args.fidelity} fidelity, exact linearization)")
    print(_g_table(res.table().drop(columns=["notes"])))
    for t in res.loops.values():
        if t.notes:
            print(f"  {t.loop}: {'; '.join(t.notes)}")
        if t.schedule is not None:
            print(f"  {t.loop} gain schedule:")
            print(_g_table(t.schedule))
    if len(res.separation):
        print("loop separation:")
        print(_g_table(res.separation))
    status = 0
    if args.verify:
        rep = verify(res.params, fidelity=args.fidelity,
                     design={n: t.v_wind for n, t in res.loops.items()})
        print(f"verification on the nonlinear closed loop (tolerance {rep.tol:g} of the step):")
        print(_g_table(rep.table.drop(columns=["kp", "ki"])))
        if not rep.ok:
            status = 1
    outs = [Output("out", out, lambda path: res.to_toml(path)),   # atomic, relative extends
            Output("plot", plot, lambda path: res.plot_bode(path))]
    if args.verify:
        outs.append(Output("verify-plot", vplot, lambda path: rep.plot(path)))
    return write_outputs(outs) or status


def register_tune(sub) -> None:
    t = _add_subcommand(
        sub, "tune", "tune every PI loop from the exact linearization",
        "Tune the PI loops of a fidelity (reduced: IPBC current, IPBC voltage, pitch with its "
        "gain schedule) on each loop's plant from the exact linearization of the closed loop; "
        "print margins, bandwidth, stability and loop separation; --verify puts small steps "
        "on the nonlinear closed loop; --out writes the gains as an 'extends' parameter set. "
        "Each loop is tuned at its design wind, or where the set has no steady point of the "
        "loop's mode there at the nearest wind of its envelope that has one; choose it with "
        "--target LOOP.wind_mps=V.",
        ["swse-opt tune --params paper-1p5mw --out tuned.toml --plot bode.png --verify",
         "swse-opt tune --target ipbc_current.bandwidth_rad_s=628 --target pitch.zeta=0.8 "
         "--target pitch.omega_n_rad_s=3"])
    add_params_option(t, "paper-1p5mw")
    _add_fidelity(t, "loops to tune: ")
    t.add_argument("--target", action="append", default=[], metavar="LOOP.KEY=VALUE",
                   help="a loop target, e.g. ipbc_voltage.bandwidth_rad_s=50, "
                        "pitch.zeta=0.7, ipbc_voltage.pm_deg=60 (repeatable)")
    t.add_argument("--wind", type=wind_speeds, default=None, metavar="V1,V2,...",
                   help="wind speeds (m/s) of the pitch gain schedule")
    t.add_argument("--verify", action="store_true",
                   help="small-step check of each loop on the nonlinear closed loop")
    t.add_argument("--verify-plot", metavar="FILE", help="figure of the verification steps")
    add_output_options(t, out="tuned gains (.toml, an 'extends' override)",
                       plot="Bode plot of the loops (.png, .pdf or .svg)")
    t.set_defaults(func=cmd_tune)


# --------------------------------------------------------------------------- schedule

def cmd_schedule(args) -> int:
    """``swse-opt schedule``: print the scheduler's summary, write ``--out`` / ``--plot``."""
    from .scheduling.api import schedule, summary_lines

    if args.resume:
        raise SwseError(RESUME_SCHEDULE_REFUSED)
    outs = check_outputs(args)
    sc, wind = _scenario_from_args(args)
    if sc is None and wind is None:
        raise SwseError("give --case N, --scenario NAME|FILE or --wind-file FILE")
    _refuse_scenario_wind(outs, sc)
    res = schedule(args.params, scenario=sc, wind=wind, method=args.method,
                   horizon_s=args.horizon, dt_s=args.dt, forecast=args.forecast,
                   t_end=args.t_end, in_the_loop=args.in_the_loop,
                   bound=not args.no_bound, progress=not args.quiet, fidelity=args.fidelity)
    for line in summary_lines(res):
        print(line)

    def write_table_out(path):
        from .outputs import write_table

        df = res.to_pandas() if hasattr(res, "to_pandas") else res.setpoints_to_pandas()
        write_table(df, path, res.incomplete_note)
    todo = [Output("out", outs.get("out"), write_table_out)]
    if "plot" in outs:
        todo.append(Output("plot", outs["plot"], lambda path: _save_figure(res.plot(), 120)(path)))
    rc = write_outputs(todo)
    if not res.complete:
        print(f"{PROG}: {res.incomplete_note}; the outputs hold the run so far, marked "
              "incomplete", file=sys.stderr)
        return 130
    return rc


RESUME_SCHEDULE_REFUSED = (
    "--resume cannot continue a schedule exactly: each setpoint depends on scheduler state "
    "its output does not hold (the forecast errors measured for the ramp-down reserve, the "
    "solver's warm start and plan), so a continued run would differ from an uninterrupted "
    "one; rerun without --resume")
"""Why ``schedule --resume`` is refused (one line)."""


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
    s.add_argument("--resume", action="store_true",
                   help="refused, with the reason: a schedule cannot be continued exactly")
    _add_fidelity(s, "closed-loop model of --in-the-loop: ")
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


def cmd_fit_turbine(args) -> int:
    """``swse-opt fit-turbine``: fit the turbine and rate the plant for it, print the system
    score next to the curve, write an extends override."""
    from .turbine_data import (
        fit_power_curve,
        load_power_curve_csv,
        oedb_power_curve,
        write_override,
    )

    check_outputs(args, {"out": (".toml",)})   # before the fit, which takes a while
    if args.oedb:
        curve = oedb_power_curve(args.oedb)
    else:
        curve = load_power_curve_csv(
            args.power_curve, rated_w=None if args.rated_kw is None else args.rated_kw * 1e3,
            rotor_diameter_m=args.diameter)
    fit = fit_power_curve(curve, base=args.params, cp_source=args.cp,
                          turbulence_intensity=args.ti, efficiency=args.efficiency,
                          ael_ratio=args.ael_ratio, rotor_inertia_kg_m2=args.inertia,
                          tune_loops=not args.no_tune, closed_loop=not args.no_closed_loop)
    for line in fit_report_lines(fit):
        print(line)
    with atomic_path(args.out) as tmp:
        write_override(fit, tmp)
    print(f"wrote {args.out}")
    return 0


def register_fit_turbine(sub) -> None:
    ft = _add_subcommand(
        sub, "fit-turbine", "fit the turbine to a manufacturer's power curve, rate the plant",
        "Fit radius, gear ratio, speed range, region 2 1/2 and Cp (scale or table) of the "
        "model's turbine to a power curve; rate the electrolyzer (--ael-ratio), rectifier, "
        "buck, B2B converter and DC link for it, take the rotor inertia from the diameter "
        "(or --inertia), cut-in and cut-out from the curve, re-tune the loop gains; print the "
        "system's steady and closed-loop power next to the curve and write an 'extends' "
        "override that --params accepts.",
        ["swse-opt fit-turbine --oedb E-70/2300 --out e70.toml",
         "swse-opt fit-turbine --oedb N117/2400 --ael-ratio 0.6 --out n117.toml",
         "swse-opt fit-turbine --power-curve curve.csv --diameter 77 --out my_turbine.toml"])
    src = ft.add_mutually_exclusive_group(required=True)
    src.add_argument("--power-curve", metavar="FILE",
                     help="CSV: wind_speed_mps,power_kw (or power_w / power_mw)")
    src.add_argument("--oedb", metavar="NAME", help="turbine type in windpowerlib's OpenEnergy "
                     "database, e.g. E-82/2000 (pip install \"swse_opt[data]\")")
    ft.add_argument("--out", required=True, metavar="FILE", help="TOML file for the override")
    ft.add_argument("--params", default="realistic-1p5mw", metavar="NAME|FILE",
                    help="base parameter set (its technology is kept, its ratings replaced)")
    ft.add_argument("--cp", choices=("scale", "table"), default="scale", help="Cp scale or table")
    ft.add_argument("--diameter", type=_positive_float,
                    help="rotor diameter (m, > 0) of a CSV curve")
    ft.add_argument("--rated-kw", type=_positive_float,
                    help="rated power (kW, > 0) of a CSV curve")
    ft.add_argument("--ti", type=float, default=0.10, help="turbulence intensity of the curve's "
                    "10-min averages (0: fit the steady model curve)")
    ft.add_argument("--efficiency", type=float, default=1.0,
                    help="drive-train x generator efficiency multiplying Cp")
    ft.add_argument("--ael-ratio", type=_positive_float, default=1.0, metavar="R",
                    help="electrolyzer rated DC power / turbine rating, in (0, 1]")
    ft.add_argument("--inertia", type=_positive_float, metavar="KG_M2",
                    help="rotor (blades + hub) inertia about the rotor axis (kg m^2); default "
                         "from the rotor diameter by the reference-turbine scaling law")
    ft.add_argument("--no-tune", action="store_true", help="keep the base set's loop gains")
    ft.add_argument("--no-closed-loop", action="store_true",
                    help="skip the closed-loop runs of the system score")
    ft.set_defaults(func=cmd_fit_turbine)

# --------------------------------------------------------------------------- dlc

def _dlc_groups(text: str) -> list[str]:
    """argparse type of ``--only``: a comma list of case groups of ``swse-opt dlc``."""
    from .studies.dlc import DLC_GROUPS

    vals = [x.strip() for x in text.split(",") if x.strip()]
    bad = [v for v in vals if v not in DLC_GROUPS]
    if not vals or bad:
        raise argparse.ArgumentTypeError(f"unknown case group {bad[0] if bad else text!r}; "
                                         f"allowed: {', '.join(DLC_GROUPS)}")
    return vals


def cmd_dlc(args) -> int:
    """``swse-opt dlc``: the design-load-case table of a parameter set."""
    from .control import make_executor
    from .outputs import write_table
    from .params import load_params
    from .studies.dlc import design_load_cases, plot_table, run_table, table_summary

    outs = check_outputs(args)
    p = load_params(args.params)
    cases = design_load_cases(p, args.turbulence_class, args.seeds, args.duration,
                              args.wind_step, args.hub_height)
    if args.only:
        cases = [c for c in cases if c.dlc in args.only]
    kind = args.executor or ("local" if args.jobs == 1 else "processes")
    ex, close = make_executor(kind, args.jobs, args.scheduler)

    def progress(k, n):
        if not args.quiet:
            print(f"\r  {k}/{n} cases", end="" if k < n else "\n", file=sys.stderr, flush=True)
    try:
        df = run_table(p, cases, executor=ex, progress=progress)
    finally:
        close()
    cols = ["case", "dlc", "v_mean_mps", "trips", "omega_max_pu", "u_ac_min_pu", "u_ac_max_pu",
            "pitch_travel_deg", "rate_limited_pct", "e_ael_kwh", "settled", "restarted"]
    print(f"design load cases on {p.name}: {len(df)} runs, class {args.turbulence_class}")
    print(_float_table(df[cols]))
    s = table_summary(df)
    print(f"trips {s['trips']} (in {s['cases_with_trip']} runs), not settled "
          f"{s['not_settled']}, stopped {s['stopped']}, not restarted {s['not_restarted']}; "
          f"rotor speed max {s['omega_max_pu']:.4f} pu (trip {p.protection.omega_trip:g}), "
          f"U_ac {s['u_ac_min_pu']:.4f}-{s['u_ac_max_pu']:.4f} pu")
    return write_outputs([
        Output("out", outs.get("out"), lambda path: write_table(df, path)),
        Output("plot", outs.get("plot"), lambda path: _save_figure(plot_table(df, p), 110)(path))])


def register_dlc(sub) -> None:
    d = _add_subcommand(
        sub, "dlc", "IEC 61400-1-style design-load-case table",
        "Run the design load cases of a parameter set on the reduced model: normal turbulence "
        "(Kaimal, every --wind-step m/s from cut-in to cut-out, --seeds seeds), a settle "
        "test, extreme operating gusts, normal shutdown, emergency stop, a storm above cut-out "
        "and an electrolyzer trip at full load; print trips, rotor speed, U_ac range, pitch "
        "travel and energy per case (docs/dlc.md).",
        ["swse-opt dlc --params realistic-1p5mw-ael60 --jobs 2 --out dlc.csv --plot dlc.png",
         "swse-opt dlc --params my_turbine.toml --seeds 2 --duration 120 --only EOG,storm"])
    add_params_option(d, "paper-1p5mw-ael60")
    d.add_argument("--class", dest="turbulence_class", choices=("A+", "A", "B", "C"),
                   default="B", help="IEC turbulence class (I_ref)")
    d.add_argument("--seeds", type=int, default=6, metavar="N", help="turbulence seeds per wind")
    d.add_argument("--duration", type=_positive_float, default=600.0, metavar="S",
                   help="length of each normal-turbulence run (s)")
    d.add_argument("--wind-step", type=_positive_float, default=2.0, metavar="M/S",
                   help="spacing of the normal-turbulence winds")
    d.add_argument("--hub-height", type=_positive_float, default=80.0, metavar="M",
                   help="hub height (Kaimal length scale, EOG)")
    d.add_argument("--only", type=_dlc_groups, default=None, metavar="GROUPS",
                   help="comma list of case groups (1.1/1.2, settle, EOG, 4.1, 5.1, storm, "
                        "ael-trip)")
    d.add_argument("--jobs", type=int, default=1, metavar="N", help="parallel workers")
    d.add_argument("--executor", choices=("local", "processes", "dask"), default=None,
                   help="where cases run (default: local for --jobs 1, else processes)")
    d.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="Dask scheduler address (--executor dask; default: a local cluster)")
    add_output_options(d, out="table (.csv or .parquet)", plot="figure (.png, .pdf or .svg)")
    d.add_argument("--quiet", action="store_true", help="no progress")
    d.set_defaults(func=cmd_dlc)


def register_list(sub) -> None:
    s = _add_subcommand(sub, "list", "list the built-in parameter sets or cases",
                        "List the built-in parameter sets (for --params) or the cases and "
                        "scenarios (for --case / --scenario).",
                        ["swse-opt list params", "swse-opt list cases"])
    s.add_argument("what", choices=("params", "cases"), help="what to list")
    s.set_defaults(func=cmd_list)


# --------------------------------------------------------------------------- parser and main

# --------------------------------------------------------------------------- annual

def cmd_annual(args) -> int:
    """``swse-opt annual``: a wind year at 1-s resolution, hourly table to ``--out``."""
    from pathlib import Path

    from .annual import DegradationParams, run_annual
    from .annual.aggregate import summary_lines

    out = Path(args.out)
    if out.suffix not in (".parquet", ".csv"):
        raise SwseError(f"--out {args.out!r}: use a .parquet or .csv file name")
    folder = out.with_name(out.name + ".chunks")
    try:
        res = run_annual(args.params, args.wind_year, args.scheduler, days=args.days,
                         jobs=args.jobs, executor=args.executor, chunk_hours=args.chunk_hours,
                         warmup_s=args.warmup, seed=args.seed, turbulence=args.turbulence,
                         hub_height_m=args.hub_height, height_law=args.height_law,
                         z0_m=args.z0, standby=args.standby,
                         degradation=DegradationParams(du0_V=args.stack_age_mv * 1e-3),
                         chunk_dir=folder, resume=args.resume, progress=not args.quiet,
                         detail_day=args.detail, scheduler_options=args.start_cost_kg,
                         engine=args.engine, carry_state=args.carry_state)
    except KeyboardInterrupt:
        n = len(list(folder.glob("chunk_*.npz"))) if folder.is_dir() else 0
        print(f"{PROG}: interrupted; {n} finished chunk(s) kept in {folder}, rerun with "
              "--resume to continue", file=sys.stderr)
        return 130
    res.write(out)
    for line in summary_lines(res):
        print(line)
    print(f"hourly table   {out}")
    if res.detail is not None:
        from .outputs import write_table

        det = out.with_name(f"{out.stem}.day{args.detail}{out.suffix}")
        write_table(res.detail, det, what="--detail")
        print(f"1-s trace      {det}")
    return 0


def _start_cost_arg(text: str) -> dict:
    """``HOT[,COLD]`` kg per start: the scheduler options of the start price."""
    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give HOT or HOT,COLD in kg") from None
    if not 1 <= len(vals) <= 2 or not all(math.isfinite(v) and v >= 0 for v in vals):
        raise argparse.ArgumentTypeError(f"{text!r}: one or two finite numbers of kg >= 0")
    return {"start_cost_kg": vals[0], "cold_start_cost_kg": vals[-1]}


def _turbulence_arg(text: str):
    from .wind import I_REF

    if text in I_REF:
        return text
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give an IEC class ({', '.join(I_REF)}) or "
                                         "an intensity in [0, 1)") from None
    if not 0.0 <= x < 1.0:
        raise argparse.ArgumentTypeError(f"turbulence intensity {text} must lie in [0, 1)")
    return x


def register_annual(sub) -> None:
    s = _add_subcommand(
        sub, "annual", "a year of operation at 1-s resolution: hydrogen, starts, curtailment by "
        "cause, stack temperature and degradation",
        "Simulate a wind year (TMY3, a timestamp/speed CSV or windpowerlib's weather format; "
        "default: the Sand Point, AK TMY3 year shipped with pvlib) at 1-s resolution on the "
        "scheduling plant with the scheduler in the loop, in chunks of days (parallel with "
        "--jobs, resumable), and write the hourly aggregates.",
        ["swse-opt annual --days 7 --out week.parquet",
         "swse-opt annual --params realistic-1p5mw --wind-year site.csv --scheduler convex "
         "--jobs 2 --out year.parquet --detail 31"])
    add_params_option(s, default="paper-1p5mw")
    s.add_argument("--wind-year", default=None, metavar="FILE",
                   help="hourly wind year; default pvlib's data/703165TY.csv (needs pvlib)")
    s.add_argument("--scheduler", choices=("greedy", "convex", "nmpc"), default="greedy",
                   help="scheduler in the loop")
    s.add_argument("--out", required=True, metavar="FILE", help="hourly table (.parquet/.csv)")
    s.add_argument("--days", type=_positive_float, default=None, metavar="N",
                   help="simulate the first N days (default: the whole record)")
    s.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes")
    s.add_argument("--executor", choices=("process", "dask"), default="process",
                   help="how --jobs run the chunks")
    s.add_argument("--resume", action="store_true",
                   help="keep the finished chunks of an interrupted run of the same inputs")
    s.add_argument("--detail", type=int, default=None, metavar="DAY",
                   help="also write the 1-s trace of day DAY (0-based) next to --out")
    s.add_argument("--chunk-hours", type=int, default=24, metavar="H",
                   help="hours per chunk (the unit of parallel work and of --resume)")
    s.add_argument("--warmup", type=int, default=3600, metavar="S",
                   help="simulated and discarded before each chunk (s)")
    s.add_argument("--seed", type=int, default=0, help="turbulence seed")
    s.add_argument("--turbulence", type=_turbulence_arg, default="A",
                   help="IEC class A+/A/B/C or an intensity sigma/V")
    s.add_argument("--hub-height", type=_positive_float, default=80.0, metavar="M")
    s.add_argument("--height-law", choices=("log", "power"), default="log")
    s.add_argument("--z0", type=_positive_float, default=None, metavar="M",
                   help="roughness length (m); default the file's or 0.03")
    s.add_argument("--standby", action="store_true",
                   help="hold a stopped stack in hot standby instead of letting it cool")
    s.add_argument("--stack-age-mv", type=float, default=0.0, metavar="MV",
                   help="cell-voltage rise already present at the start (mV)")
    s.add_argument("--start-cost-kg", type=_start_cost_arg, default=None, metavar="HOT[,COLD]",
                   help="price of a start of the hot [and the cold] stack in kg of hydrogen: "
                   "a start only where the stint it opens makes that much (default: free)")
    s.add_argument("--engine", choices=("auto", "compiled", "python"), default="auto",
                   help="per-second loop: compiled (numba kernel: greedy, perfect forecast, "
                   "analytic Cp), python (the scheduler objects), auto (compiled where it "
                   "applies)")
    s.add_argument("--carry-state", action="store_true",
                   help="serial, compiled engine: each chunk starts from the previous chunk's "
                   "end state instead of its own warm-up")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_annual)


def cmd_lcoh(args) -> int:
    """``swse-opt lcoh``: LCOH of the storage-less plant and of battery-formed plants."""
    from .economics.plants import (
        breakdown_lines,
        compare_sites,
        parse_bess,
        plot_breakdown,
        write_json,
    )

    paths = check_outputs(args, {"out": (".json",)})
    specs = [parse_bess(b) for b in args.bess]
    with _year_executor(args) as ex:
        reps = compare_sites(args.params, args.wind_year or [None], args.costs, specs, ex,
                             days=args.days, representative=args.representative,
                             start_hour=args.start_hour, seed=args.seed,
                             progress=not args.quiet,
                             annual_options=_storage_less_options(args))
    for rep in reps:
        print(f"{rep['params']}, costs {rep['costs']}, wind {rep['wind']}; year from "
              f"{rep['method']['kind']} ({rep['method']['estimator']})")
        for line in breakdown_lines(rep):
            print(line)
    out = reps[0] if len(reps) == 1 else {"sites": reps}
    return write_outputs([Output("out", paths.get("out"), lambda f: write_json(out, f)),
                          Output("plot", paths.get("plot"),
                                 lambda f: plot_breakdown(reps[0] if len(reps) == 1 else reps, f))])


@contextlib.contextmanager
def _year_executor(args):
    """The executor of ``--executor``/``--jobs``/``--dask-address`` (``make_executor``), closed
    on exit; None for serial runs."""
    from .control import make_executor

    kind = {"serial": "local", None: "local" if args.jobs == 1 else "processes"}.get(
        args.executor, args.executor)
    ex, close = make_executor(kind, args.jobs, args.dask_address)
    try:
        yield ex
    finally:
        close()


def _add_year_options(s, days_default, days_help: str, start_default: int,
                      out_help: str, plot_help: str) -> None:
    """The options ``lcoh`` and ``size`` share: costs, wind years, the simulated period (a run
    of --days or --representative days), seed, executor, outputs and progress."""
    s.add_argument("--costs", default="current-global", metavar="SET",
                   help="cost set (models/costs/NAME.toml) or a TOML file")
    s.add_argument("--wind-year", action="append", default=None, metavar="FILE",
                   help="hourly wind year; repeat for several years or sites (each reported "
                        "on its own); default pvlib's data/703165TY.csv (needs pvlib)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--days", type=_positive_float, default=days_default, metavar="N",
                   help=days_help)
    g.add_argument("--representative", type=int, default=None, metavar="K",
                   help="K representative days of the whole record instead")
    s.add_argument("--start-hour", type=int, default=start_default, metavar="H",
                   help="first hour (--days)")
    s.add_argument("--seed", type=int, default=0, help="turbulence seed")
    s.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="parallel workers (one task per plant, period and wind year)")
    s.add_argument("--executor", choices=("serial", "local", "processes", "dask"), default=None,
                   help="where the runs go (default: serial for --jobs 1, else processes; "
                        "local = serial); the result is the same on every executor")
    s.add_argument("--dask-address", default=None, metavar="tcp://HOST:PORT",
                   help="Dask scheduler address (--executor dask; default: a local cluster)")
    s.add_argument("--start-cost-kg", type=_start_cost_arg, default=None, metavar="HOT[,COLD]",
                   help="price of a start of the storage-less plant's stack in kg of hydrogen "
                   "(a stopped stack then waits in hot standby); default: free")
    s.add_argument("--carry-state", action="store_true",
                   help="storage-less plant on the compiled engine, each day started from the "
                   "previous day's end state (a whole year: --days 365; not with "
                   "--representative)")
    s.add_argument("--out", default=None, metavar="FILE.json", help=out_help)
    s.add_argument("--plot", default=None, metavar="FIG", help=plot_help)
    s.add_argument("--quiet", action="store_true", help="no progress bar")


def _storage_less_options(args) -> dict:
    """The storage-less plant's ``run_annual`` options of ``--start-cost-kg`` and
    ``--carry-state`` (:func:`swse_opt.economics.plants.storage_less_options`)."""
    from .economics.plants import storage_less_options

    if args.start_cost_kg is None and not args.carry_state:
        return {}
    if args.carry_state and args.representative is not None:
        raise SwseError("--carry-state needs --days: a representative day has no day before "
                        "whose end state it could start from")
    price = args.start_cost_kg or {}
    opts = storage_less_options(price.get("start_cost_kg", 0.0),
                                price.get("cold_start_cost_kg"), carry_state=args.carry_state)
    if not args.carry_state:
        opts["engine"] = "auto"          # compiled where it applies, else the Python engine
    return opts


def register_lcoh(sub) -> None:
    s = _add_subcommand(
        sub, "lcoh", "levelized cost of hydrogen of the storage-less plant against "
        "battery-formed plants on the same wind",
        "Simulate the storage-less plant (the annual engine) and each --bess plant (MPPT "
        "turbine, grid-forming battery, ramp-limited electrolyzer) on the same 1-s wind, scale "
        "to a year (a period of --days, default 7, or --representative K medoid days of the "
        "record) and print the LCOH by discounted cash flow with its breakdown, for each "
        "--wind-year (the runs in parallel with --jobs). The storage-less plant's Python engine "
        "(tabulated-Cp sets such as realistic-1p5mw) costs about 2 CPU s per simulated hour: "
        "keep --days short; on analytic-Cp sets such as paper-1p5mw the compiled engine runs a "
        "whole year (--days 365 --carry-state) in minutes.",
        ["swse-opt lcoh --params realistic-1p5mw --costs current-global --days 2 "
         "--bess 1500,375 --bess 1500,1500 --out lcoh.json --plot lcoh.png",
         "swse-opt lcoh --representative 4 --bess 1500,750 --costs low-cost "
         "--wind-year a.csv --wind-year b.csv --executor dask --jobs 2"])
    add_params_option(s, default="realistic-1p5mw")
    s.add_argument("--bess", action="append", default=[], metavar="KW,KWH",
                   help="a battery plant (inverter kW, nameplate kWh); repeat for several")
    _add_year_options(s, None, "simulate N days from --start-hour and scale to a year "
                      "(default 7)", 0,
                      "per plant: lcoh_per_kg, discount_rate, cash_flows, breakdown, summary",
                      "stacked-bar figure")
    s.set_defaults(func=cmd_lcoh)


def cmd_size(args) -> int:
    """``swse-opt size``: electrolyzer/turbine ratio and battery by LCOH and hydrogen."""
    from .economics.plants import write_json
    from .economics.sizing import parse_list, plot_pareto, size_lines, size_search

    paths = check_outputs(args, {"out": (".json",)})
    winds = args.wind_year or [None]
    ratios = parse_list(args.ratios, "--ratios")
    hours = parse_list(args.battery_hours, "--battery-hours")
    with _year_executor(args) as ex:
        res = size_search(args.params, winds if len(winds) > 1 else winds[0], args.costs,
                          ratios, hours, executor=ex, days=args.days,
                          representative=args.representative, start_hour=args.start_hour,
                          seed=args.seed, progress=not args.quiet,
                          annual_options=_storage_less_options(args))
    for line in size_lines(res):
        print(line)
    return write_outputs([Output("out", paths.get("out"), lambda f: write_json(res, f)),
                          Output("plot", paths.get("plot"), lambda f: plot_pareto(res, f))])


def register_size(sub) -> None:
    s = _add_subcommand(
        sub, "size", "search the electrolyzer/turbine ratio and the battery size: LCOH against "
        "hydrogen per year, Pareto front and optimum",
        "Evaluate every (ratio, battery hours) point as swse-opt lcoh does (the electrolyzer "
        "scaled at the set's current density, the battery's inverter at the electrolyzer "
        "rating, 0 h = the storage-less plant), for each --wind-year on its own, the runs in "
        "parallel with --jobs. The default run is small: 6 h from --start-hour scaled to a "
        "year, a rough screening; give --days or --representative for a study. The droop "
        "slope is not searched: the year does not depend on it (docs/lcoh.md, Sizing).",
        ["swse-opt size --params realistic-1p5mw --plot pareto.png",
         "swse-opt size --ratios 0.5,0.7,0.9 --battery-hours 0,0.5 --representative 4 "
         "--wind-year a.csv --wind-year b.csv --jobs 2"])
    add_params_option(s, default="realistic-1p5mw")
    s.add_argument("--ratios", default="0.6,0.8,1.0", metavar="R1,R2,...",
                   help="electrolyzer/turbine ratios")
    s.add_argument("--battery-hours", default="0,0.25,0.5,1", metavar="H1,H2,...",
                   help="battery energy in hours of the electrolyzer rating (0: storage-less)")
    _add_year_options(s, 0.25, "simulate N days from --start-hour and scale to a year", 8,
                      "the points, front, optimum", "Pareto figure")
    s.set_defaults(func=cmd_size)


#: Registration functions of the subcommands, in the order ``--help`` lists them.
SUBCOMMANDS = [register_curves, register_simulate, register_schedule, register_droop_sweep,
               register_tune, register_fit_turbine, register_dlc, register_list, register_annual,
               register_lcoh, register_size]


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

    rc = 130
    try:
        with interrupt_guard():
            rc = int(args.func(args) or 0)
    except (SwseError, OSError) as exc:
        print_error(exc)
        rc = 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        rc = 130
    finally:
        with defer_interrupts() as pressed:   # the status is decided: a late Ctrl-C only counts
            release_locks()
        if pressed() and rc == 0:
            rc = 130
    return rc
