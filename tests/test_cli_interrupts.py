"""Ctrl-C at seeded random points of ``droop-sweep``, ``simulate`` and ``schedule`` (a real
SIGINT to a ``python -m swse_opt`` subprocess): the exit status is 130, every row written is the
row of an uninterrupted run, the output is marked incomplete, and ``droop-sweep --resume`` and
``simulate --resume`` complete it to the uninterrupted result.

The signal is sent a seeded random delay after the run's progress bar appears on its stderr,
so it lands in the computation (CasADi calls included:
the simulation's ``mapaccum`` chunks, the droop rows' linearization and transition, the NMPC's
sqpmethod solves), never in the interpreter's start-up.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swse_opt.cli import main
from swse_opt.control.sweep import read_rows

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent


def _env():
    env = dict(os.environ)
    env.setdefault("SWSE_ROOT", str(ROOT))
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _interrupted(argv, cue: str, delay_s: float, cwd: Path, timeout: float = 240.0,
                 on_cue=None):
    """Run ``swse-opt argv``; SIGINT ``delay_s`` after ``cue`` (the run's progress bar label)
    appears on its stderr, i.e. once the run itself has started; ``(rc, stderr)``."""
    import threading

    # a pytest-xdist worker ignores SIGINT and a child inherits an ignored signal: give the
    # child the default disposition a shell gives a foreground command
    proc = subprocess.Popen([sys.executable, "-m", "swse_opt", *argv], cwd=cwd, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    err: list[str] = []
    started = threading.Event()

    def read():
        for chunk in iter(lambda: proc.stderr.read(1), ""):
            err.append(chunk)
            if not started.is_set() and cue in "".join(err[-200:]):
                started.set()
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    started.wait(timeout)
    if on_cue is not None:
        on_cue()
    if delay_s == float("inf"):
        proc.wait(timeout)
    else:
        time.sleep(delay_s)
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    proc.wait(timeout)
    reader.join(timeout)
    proc.stderr.close()
    return proc.returncode, "".join(err)


def _run_phase(argv, cue: str, cwd: Path) -> float:
    """Seconds from ``cue`` on stderr to the exit of an uninterrupted ``swse-opt argv``."""
    t0 = []
    rc, _ = _interrupted(argv, cue, float("inf"), cwd, on_cue=lambda: t0.append(time.perf_counter()))
    assert rc == 0 and t0
    return time.perf_counter() - t0[0]


def _delays(rng: random.Random, phase_s: float, lo: float = 0.1, hi: float = 0.9,
            n: int = 6) -> list[float]:
    """Seeded delays after the progress cue, as fractions ``lo``-``hi`` of the run phase just
    measured (:func:`_run_phase`), each trial's range 0.6 times the one before: the signal
    lands inside the computation whatever the machine's speed, also when the measured run was
    slower than the later ones (it is the first: it fills the on-disk caches, and a loaded
    machine can slow it further). No time limit is asserted; the time only places the signal."""
    return [rng.uniform(lo, hi) * phase_s * 0.6 ** k for k in range(n)]


def _first_line(path: Path) -> str:
    with open(path) as fh:
        return fh.readline()


def _same_rows(part: pd.DataFrame, ref: pd.DataFrame, skip=()) -> None:
    """Every row of ``part`` equals the row of ``ref`` at its position."""
    assert len(part) <= len(ref)
    for c in ref.columns:
        if c in skip:
            continue
        a, b = part[c].to_numpy(), ref[c].to_numpy()[:len(part)]
        if a.dtype.kind == "f" or b.dtype.kind == "f":
            np.testing.assert_allclose(a.astype(float), b.astype(float), rtol=1e-12, atol=0,
                                       equal_nan=True, err_msg=c)
        else:
            assert (a.astype(str) == b.astype(str)).all(), c


def _check_table(out: Path, ref: pd.DataFrame, rc: int, err: str, skip=()) -> bool:
    """The invariants of one interrupted run's table; True when it is marked incomplete."""
    assert rc in (0, 130), err
    assert "Traceback" not in err
    if not out.exists():   # interrupted before the run started: nothing written
        assert rc == 130
        return False
    part = pd.read_csv(out, comment="#")
    marked = _first_line(out).startswith("# incomplete")
    _same_rows(part, ref, skip)
    if not marked:   # finished (a Ctrl-C while writing lets the outputs finish, whole)
        assert len(part) == len(ref)
    else:
        assert rc == 130
    return marked


def test_droop_sweep_interrupts_keep_only_true_rows_and_resume_completes(tmp_path):
    argv = ["droop-sweep", "--x", "0.2,0.4,0.6,0.8", "--wind", "12.5", "--verify"]
    # the uninterrupted run that places the signals is the reference
    phase = _run_phase([*argv, "--out", "ref.csv"], "droop sweep", tmp_path)
    ref_out = tmp_path / "ref.csv"
    ref = read_rows(ref_out)
    assert not _first_line(ref_out).startswith("#")
    rng = random.Random(20261225)
    hit = 0
    for trial, delay in enumerate(_delays(rng, phase, 0.35, 0.9)):
        out = tmp_path / f"s{trial}.csv"
        rc, err = _interrupted([*argv, "--out", out.name], "droop sweep", delay, tmp_path)
        assert rc in (0, 130) and "Traceback" not in err, err
        if rc == 130 and out.exists() and not _first_line(out).startswith("# incomplete"):
            # the signal came after the last row: the sweep's file is whole and true (a
            # clean-clone run met this), not a hit inside the sweep
            assert not out.with_name(out.name + ".incomplete").exists()
            whole = read_rows(out)
            assert len(whole) == len(ref)
            _same_rows(whole, ref)
        elif rc == 130 and out.exists():
            hit += 1
            assert out.with_name(out.name + ".incomplete").exists()
            part = read_rows(out)
            assert len(part) < len(ref)
            _same_rows(part, ref)
        assert main([*argv, "--quiet", "--out", str(out), "--resume"]) == 0
        done = read_rows(out)
        assert not _first_line(out).startswith("#")
        assert not out.with_name(out.name + ".incomplete").exists()
        assert len(done) == len(ref)
        _same_rows(done.sort_values("x").reset_index(drop=True), ref)
        assert not out.with_name(out.name + ".lock").exists()
        if hit:
            break
    assert hit   # a Ctrl-C landed inside the sweep


def test_simulate_interrupts_keep_true_samples_and_resume_completes(tmp_path):
    argv = ["simulate", "--case", "4", "--t-end", "600"]   # a run phase of seconds
    # the uninterrupted run that places the signals is the reference
    phase = _run_phase([*argv, "--out", "ref.csv", "--events", "ref_e.csv"], "simulate case4",
                       tmp_path)
    ref, ref_ev = pd.read_csv(tmp_path / "ref.csv"), pd.read_csv(tmp_path / "ref_e.csv")
    rng = random.Random(7)
    marked = 0
    for trial, delay in enumerate(_delays(rng, phase)):
        out, ev = tmp_path / f"r{trial}.csv", tmp_path / f"e{trial}.csv"
        rc, err = _interrupted([*argv, "--out", out.name, "--events", ev.name],
                               "simulate case4", delay, tmp_path)
        state = out.with_name(out.name + ".state.json")
        if _check_table(out, ref, rc, err):
            marked += 1
            assert _first_line(ev).startswith("# incomplete")   # the events too
            assert "interrupted" in pd.read_csv(ev, comment="#").kind.tolist()
            assert state.exists() and "--resume" in err
            # continued from the last sample written, with the exact state saved there
            assert main([*argv, "--quiet", "--out", str(out), "--events", str(ev),
                         "--resume"]) == 0
            assert not _first_line(out).startswith("#") and not state.exists()
            done = pd.read_csv(out)
            assert len(done) == len(ref)
            _same_rows(done, ref)
            pd.testing.assert_frame_equal(pd.read_csv(ev), ref_ev)
        assert not list(tmp_path.glob("*.partial*"))   # no temporary file left behind
        assert not out.with_name(out.name + ".lock").exists()
        if marked:
            break
    assert marked   # a Ctrl-C landed inside the run


def test_schedule_interrupts_keep_true_steps_marked_incomplete(tmp_path):
    t = np.arange(0.0, 450.01, 0.5)
    pd.DataFrame({"t_s": t, "v_mps": 9.0 + 1.5 * np.sin(t / 7.0)}).to_csv(tmp_path / "w.csv",
                                                                           index=False)
    argv = ["schedule", "--wind-file", "w.csv", "--params", "paper-1p5mw", "--method", "nmpc",
            "--t-end", "400", "--no-bound"]
    # the uninterrupted run that places the signals is the reference
    phase = _run_phase([*argv, "--out", "ref.csv"], "nmpc", tmp_path)
    ref = pd.read_csv(tmp_path / "ref.csv")
    rng = random.Random(11)
    marked = 0
    for trial, delay in enumerate(_delays(rng, phase)):
        out = tmp_path / f"s{trial}.csv"
        rc, err = _interrupted([*argv, "--out", out.name], "nmpc", delay, tmp_path)
        marked += _check_table(out, ref, rc, err, skip=("solve_time_s",))
        if marked:
            break
    assert marked   # a Ctrl-C landed inside the run
