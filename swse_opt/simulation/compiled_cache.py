"""CasADi Functions compiled to C shared libraries, cached on disk across processes.

:func:`compiled` generates C for a Function (CasADi's code generator), compiles it with the
system C compiler into a shared library and loads it back (``casadi.external``). The library is
stored under a key that hashes the Function's serialisation (CasADi's own, from which the C is
generated), the compiler command and flags, the version of the source transformation
(:data:`SOURCE_VERSION`) and the CasADi version: the serialisation holds every
number of the parameter set and every expression of the model, so a change of either gives a new
key, and an entry is never reused for anything else. The next
process (or stepper) with the same function loads the library in milliseconds instead of
compiling again.

Where: ``$SWSE_OPT_CACHE`` if set (``off`` disables compilation), else the user cache folder
(``$XDG_CACHE_HOME/swse_opt`` or ``~/.cache/swse_opt``; ``~/Library/Caches/swse_opt`` on macOS),
subfolder ``compiled``.

The C is generated from ``f`` with common subexpressions merged (CasADi's ``cse``): the RK4
substeps of a sample repeat every input-only expression, and the compiler's own elimination does
not catch them all. CasADi's scalar helpers (``casadi_fmax``, ``casadi_fmin``, ``casadi_sq``,
``casadi_fabs``) are made ``static inline`` and ``fmax``/``fmin`` are written out with the C99
semantics (:func:`_inline_helpers`): as generated they are global functions, which ``-fPIC``
forbids inlining, and ``fmax``/``fmin`` are calls into libm; the closed-loop sample map has
about 2100 of them per sample, and inlined it runs in about half the time, bit-identical.

Safety: a library is compiled under a unique temporary name in the cache folder and moved into
place with an atomic rename, so concurrent writers never expose a half-written file (the last
rename wins, with identical content). Every library is checked after loading against the
uncompiled Function at a probe point; an entry that does not load or does not agree (corrupt,
truncated, foreign) is rebuilt. When no compiler is found, the cache folder cannot be written
or compiling fails, the uncompiled Function is returned with the reason recorded
(:attr:`Compiled.note`); nothing raises.
"""

from __future__ import annotations

import hashlib
import os
import platform
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["Compiled", "compiled", "cache_dir", "forget_loaded", "FLAGS", "ENV"]

ENV = "SWSE_OPT_CACHE"
"""Environment variable naming the cache folder (``off``, ``0`` or ``none``: do not compile)."""

FLAGS = ("-O1", "-fno-math-errno")
"""Compiler flags. On the case-5 sample map ``-O1 -fno-math-errno`` ran as fast as ``-O2`` (and
as CasADi's JIT) and compiled in about 60 % of the time; no flag that changes floating-point
results (the output is bit-identical to the uncompiled map)."""

_LOADED: dict[str, ca.Function] = {}
"""Libraries loaded in this process, by key."""


@dataclass(frozen=True)
class Compiled:
    """Result of :func:`compiled`.

    Attributes
    ----------
    function : casadi.Function
        The compiled Function, or the original one when ``status == "uncompiled"``.
    status : str
        ``"loaded"`` (already in this process), ``"cached"`` (library from disk), ``"compiled"``
        (compiled now and stored) or ``"uncompiled"``.
    note : str
        Why it is uncompiled, or what was rebuilt; empty otherwise.
    path : pathlib.Path or None
        The library.
    compile_s : float
        Time spent compiling (s), 0 when none.
    """

    function: ca.Function
    status: str
    note: str = ""
    path: Path | None = None
    compile_s: float = 0.0


def forget_loaded() -> None:
    """Forget the libraries loaded in this process: the next :func:`compiled` reads the disk,
    as a new process would (benchmarks of the cached build)."""
    _LOADED.clear()


def cache_dir() -> Path | None:
    """The folder of compiled libraries, or None when ``$SWSE_OPT_CACHE`` switches it off."""
    env = os.environ.get(ENV)
    if env is not None:
        if env.strip().lower() in ("off", "0", "none", "no", "false"):
            return None
        return Path(env).expanduser() / "compiled"
    if sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    elif os.name == "nt":
        base = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "swse_opt" / "compiled"


def _compiler() -> tuple[list[str] | None, str]:
    """The compiler command (``$CC`` or the first of cc, gcc, clang) or None and why."""
    cc = os.environ.get("CC")
    if cc:
        cmd = shlex.split(cc)
        if shutil.which(cmd[0]) is None:
            return None, f"the C compiler {cmd[0]!r} named by $CC was not found"
        return cmd, ""
    for name in ("cc", "gcc", "clang"):
        path = shutil.which(name)
        if path:
            return [path], ""
    return None, "no C compiler found (cc, gcc or clang on the PATH, or $CC)"


def _probe_inputs(f: ca.Function) -> list[np.ndarray]:
    """A deterministic, non-trivial input for every argument (0.5 .. 1.5)."""
    out = []
    for i in range(f.n_in()):
        n = f.numel_in(i)
        out.append(np.reshape(1.0 + 0.5 * np.sin(np.arange(1, n + 1)), f.size_in(i), order="F"))
    return out


def _agrees(fa: ca.Function, fb: ca.Function, args) -> bool:
    ra, rb = fa.call(args), fb.call(args)
    return all(np.allclose(np.asarray(a), np.asarray(b), rtol=1e-9, atol=1e-12, equal_nan=True)
               for a, b in zip(ra, rb, strict=True))


def _load(name: str, path: Path, f: ca.Function, args) -> ca.Function | None:
    try:
        ext = ca.external(name, str(path))
    except Exception:  # noqa: BLE001 - any loader failure means "rebuild"
        return None
    try:
        return ext if _agrees(ext, f, args) else None
    except Exception:  # noqa: BLE001
        return None


def _with_cse(f: ca.Function) -> ca.Function:
    """``f`` with common subexpressions merged (SX only; identical results, fewer operations:
    on the case-5 closed-loop sample map 20563 instead of 28301 instructions per sample with the
    generator losses, 10263 instead of 13790 before them; when it was introduced, compiled 30 %
    faster and in 60 % of the compilation time)."""
    return ca.Function(f.name(), f.sx_in(), f.call(f.sx_in()), f.name_in(), f.name_out(),
                       {"cse": True})


_HELPER = re.compile(r"^casadi_real (casadi_(?:fmax|fmin|sq|fabs))\(", re.M)
_C99 = {"return fmax(x, y);": "return (x >= y || y != y) ? x : y;",
        "return fmin(x, y);": "return (x <= y || y != y) ? x : y;"}
SOURCE_VERSION = "cse+inline-helpers-1"
"""Tag of the C source transformation, part of the cache key."""


def _inline_helpers(src: str) -> str:
    """CasADi's generated C with its scalar helpers ``static inline`` and ``fmax``/``fmin``
    without the libm call.

    ``(x >= y || y != y) ? x : y`` is C99 ``fmax``: the other argument when one is NaN (NaN only
    when both are), else the larger one, the first of two equal ones (as glibc:
    ``fmax(-0.0, 0.0)`` is ``-0.0``); ``fmin`` likewise (pinned against the uncompiled Function,
    NaN, infinities and signed zeros included, by ``tests/test_compiled_cache.py``). Text that is
    not there (another CasADi version) is left as generated: the result is then correct, only
    slower.
    """
    src = _HELPER.sub(r"static inline casadi_real \1(", src)
    for old, new in _C99.items():
        src = src.replace(old, new)
    return src


def compiled(f: ca.Function, folder: Path | str | None = None, flags=FLAGS) -> Compiled:
    """``f`` compiled to a shared library, from the on-disk cache when possible.

    Parameters
    ----------
    f : casadi.Function
        An SX Function (self-contained C; anything else is returned uncompiled).
    folder : path, optional
        Cache folder (default :func:`cache_dir`).
    flags : sequence of str
        Compiler flags besides ``-shared -fPIC``.

    Returns
    -------
    Compiled
        Never raises for a missing compiler, an unwritable folder or a failed compilation: the
        result is then ``status="uncompiled"`` with ``f`` itself and the reason in ``note``.
    """
    folder = cache_dir() if folder is None else Path(folder)
    if folder is None:
        return Compiled(f, "uncompiled", f"compilation switched off (${ENV}=off)")
    if os.name == "nt":
        return Compiled(f, "uncompiled", "the compiled cache is not supported on Windows")
    if not f.is_a("SXFunction"):     # an MX graph may call libraries the C would not link
        return Compiled(f, "uncompiled", f"{f.name()} is not an SX Function")
    cmd, why = _compiler()
    if cmd is None:
        return Compiled(f, "uncompiled", why)
    name = f.name()
    key = hashlib.sha256("\0".join([f.serialize(), " ".join(cmd), " ".join(flags),
                                    SOURCE_VERSION,
                                    ca.__version__, platform.machine()]).encode()).hexdigest()[:40]
    hit = _LOADED.get(key)
    if hit is not None:
        return Compiled(hit, "loaded", "", folder / f"{name}-{key}.so")
    path = folder / f"{name}-{key}.so"
    args = _probe_inputs(f)
    note = ""
    if path.exists():
        ext = _load(name, path, f, args)
        if ext is not None:
            _LOADED[key] = ext
            return Compiled(ext, "cached", "", path)
        note = f"rebuilt {path.name}: the cached library did not load or disagreed"
    t0 = time.perf_counter()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
            cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
            cg.add(_with_cse(f))
            src = Path(tmp) / f"{name}.c"
            src.write_text(_inline_helpers(cg.dump()))
            lib = Path(tmp) / f"{name}.so"
            res = subprocess.run([*cmd, *flags, "-shared", "-fPIC", str(src), "-o", str(lib)],
                                 capture_output=True, text=True)
            if res.returncode != 0:
                first = (res.stderr.strip().splitlines() or ["no message"])[0]
                return Compiled(f, "uncompiled", f"compiling {name} failed: {first}")
            # loaded under its unique temporary name (a library already loaded from ``path``,
            # e.g. the rejected entry, would be returned again by the loader for that name)
            ext = _load(name, lib, f, args)
            if ext is None:
                return Compiled(f, "uncompiled", f"the library compiled from {name} did not "
                                "load or disagreed with it")
            os.replace(lib, path)          # atomic: readers see the old file or the new one
    except OSError as exc:
        return Compiled(f, "uncompiled", f"cache folder {folder} not usable: {exc}")
    _LOADED[key] = ext
    return Compiled(ext, "compiled", note, path, time.perf_counter() - t0)
