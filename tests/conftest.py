import os

import pytest
from hypothesis import settings

from swse_opt import load_params, memo
from swse_opt.simulation import Stepper, build_closed_loop

# The suite runs the uncompiled sample map unless told otherwise: compiling every parameter set
# it simulates would cost seconds each on a fresh machine. test_compiled_cache.py checks that the
# compiled map (the default for users) gives the same results.
os.environ.setdefault("SWSE_OPT_CACHE", "off")

# Hypothesis draws the same examples on every run and machine (docs/testing.md): a property
# test without its own seed is not left to the random draw of the day (a failing example found
# once would otherwise pass the next run, or fail one CI run in some), and no example database
# is replayed (a fresh clone and a used work tree run the same examples).
settings.register_profile("swse", derandomize=True, database=None)
# SWSE_HYPOTHESIS_PROFILE=random with --hypothesis-seed=N draws other examples (a search for
# failures by hand; CI runs the derandomized profile).
settings.register_profile("random", derandomize=False, database=None)
settings.load_profile(os.environ.get("SWSE_HYPOTHESIS_PROFILE", "swse"))


@pytest.fixture(scope="session")
def params():
    return load_params("paper-1p5mw")


@pytest.fixture(scope="session")
def params60():
    return load_params("paper-1p5mw-ael60")


@pytest.fixture(scope="module")
def paper():
    """The paper set and its reduced closed-loop stepper (built once per test module)."""
    p = load_params("paper-1p5mw")
    return p, Stepper.build(build_closed_loop(p), p.supervisor.sample)


#: ``SWSE_TEST_FRESH_CACHES=1``: every test module starts from empty model caches (the suite
#: then takes longer: each module rebuilds its availability tables, stepper models ...).
FRESH_CACHES = os.environ.get("SWSE_TEST_FRESH_CACHES", "") not in ("", "0")


def _arrays(value, depth: int = 0):
    """The numpy arrays a cached value holds (itself, its dataclass fields, its tuple/list
    items; dicts are memos of their own and are left out)."""
    import dataclasses

    import numpy as np

    if isinstance(value, np.ndarray):
        yield value
    elif depth < 3 and isinstance(value, (tuple, list)):
        for v in value:
            yield from _arrays(v, depth + 1)
    elif depth < 3 and dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            yield from _arrays(getattr(value, f.name, None), depth + 1)


def _fingerprint(value) -> tuple:
    import hashlib

    return tuple(hashlib.blake2b(a.tobytes(), digest_size=16).hexdigest()
                 for a in _arrays(value) if a.dtype != object)


_SEEN: dict[int, tuple[object, tuple]] = {}     # id(value) -> (value, fingerprint when first seen)


def _check_cached_values_unchanged() -> None:
    """Fail when a test changed a cached value in place (the caches are shared between test
    modules; a value must stay what its factory returned), and register the new ones."""
    changed = []
    for (_, key), (_, value) in list(memo._CACHE.items()):
        seen = _SEEN.get(id(value))
        if seen is not None and seen[0] is value:
            if _fingerprint(value) != seen[1]:
                changed.append(key)
        else:
            _SEEN[id(value)] = (value, _fingerprint(value))
    assert not changed, (f"cached model data changed in place by a test: {changed} (copy "
                         "before modifying a cached array)")


@pytest.fixture(autouse=True, scope="module")
def _model_caches():
    """The model caches (:mod:`swse_opt.memo` and the package's ``lru_cache``s) are shared
    between the test modules of a process or pytest-xdist worker: their values are pure
    functions of the parameter values they are keyed on (identity, then equality; checked in
    tests/test_memo.py), so a value another module built equals the one this module would
    build, and a test's result does not depend on what ran before it. Building them once per
    worker instead of once per module saves the availability tables (seconds per parameter
    set) and model builds of most modules. A cached array a test changed in place would break
    that: each module's end checks that every cached array is as it was built.
    ``SWSE_TEST_FRESH_CACHES=1`` empties the caches before every module instead (each module
    then sees exactly what it would alone)."""
    if FRESH_CACHES:
        memo.clear_caches()
        yield
        return
    _check_cached_values_unchanged()
    yield
    _check_cached_values_unchanged()


@pytest.fixture(autouse=True)
def _no_pending_interrupt():
    """Every test starts with no Ctrl-C counted (a test that counts one on purpose must not
    make a later test's ``check_interrupt`` raise) and leaves SIGINT's handler as it found it."""
    import signal

    from swse_opt import safe_io

    handler = signal.getsignal(signal.SIGINT)
    safe_io.reset_interrupts()
    safe_io._state["depth"] = 0
    yield
    safe_io.reset_interrupts()
    safe_io._state["depth"] = 0
    signal.signal(signal.SIGINT, handler)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """With ``SWSE_TEST_CPU_LOG=FILE``: append ``nodeid cpu_s`` per test to FILE, the CPU
    seconds of its setup, call and teardown in this process and in the child processes it
    waited for (CLI runs, notebook kernels). On a shared machine a test's wall time grows with
    the load; its CPU time does not, so the suite's time at load 1 is estimated from these."""
    log = os.environ.get("SWSE_TEST_CPU_LOG")
    if not log:
        yield
        return
    import resource
    import time

    def cpu():
        c = resource.getrusage(resource.RUSAGE_CHILDREN)
        return time.process_time() + c.ru_utime + c.ru_stime

    t0 = cpu()
    yield
    dt = cpu() - t0
    _WORKER["cpu_s"] += dt
    _WORKER["tests"] += 1
    with open(log, "a") as fh:
        fh.write(f"{item.nodeid} {dt:.3f}\n")


_WORKER = {"cpu_s": 0.0, "tests": 0}


def pytest_sessionfinish(session, exitstatus):
    """With ``SWSE_TEST_CPU_LOG=FILE``: one line ``# worker NAME cpu_s tests`` per process
    that ran tests (a pytest-xdist worker, or the one process without ``-n``), so the balance
    of the workers shows."""
    log = os.environ.get("SWSE_TEST_CPU_LOG")
    worker = getattr(session.config, "workerinput", None)
    if not log or not _WORKER["tests"] or (
            worker is None and session.config.pluginmanager.hasplugin("dsession")):
        return     # the pytest-xdist controller runs no test itself
    name = worker["workerid"] if worker else "main"
    with open(log, "a") as fh:
        fh.write(f"# worker {name} {_WORKER['cpu_s']:.3f} {_WORKER['tests']}\n")


def pytest_collection_modifyitems(session, config, items):
    """Test files holding a ``slow`` test run first, each file's tests kept together and in
    their order (its module fixtures are built once): under pytest-xdist (``--dist worksteal``,
    pyproject.toml) the long tests then start while the short ones can still fill the other
    workers, instead of one of them ending the run alone."""
    slow = {item.module.__name__ for item in items
            if item.get_closest_marker("slow") is not None and hasattr(item, "module")}
    items.sort(key=lambda item: getattr(getattr(item, "module", None), "__name__", "") not in slow)
