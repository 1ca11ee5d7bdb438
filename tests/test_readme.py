"""Every shell command and Python block of the READMEs runs, as written, on the installed package.

``README.md`` and ``examples/README.md``.
The blocks run in one temporary folder holding a copy of ``examples/`` (as the README's tour
instructs), with the console script ``swse-opt`` and ``python`` of the interpreter running the
tests first on ``PATH``. A block is skipped only when the line before its opening fence is a
``<!-- no-test ... -->`` comment, and only the installation and test-suite lines and the copy of
``examples/`` itself may be skipped that way.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
_FENCE = re.compile(r"^```(\w+)\s*$")
_MAY_SKIP = ("pip install", "cp -r examples")


def readme_blocks(text: str) -> list[tuple[int, str, str, bool]]:
    """Fenced blocks of the README: ``(line, language, code, skipped)``."""
    lines = text.splitlines()
    out, i = [], 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        j = i + 1
        while not lines[j].startswith("```"):
            j += 1
        prev = next((ln.strip() for ln in reversed(lines[:i]) if ln.strip()), "")
        out.append((i + 1, m.group(1), "\n".join(lines[i + 1:j]) + "\n",
                    prev.startswith("<!-- no-test")))
        i = j + 1
    return out


READMES = ("README.md", "examples/README.md")
BLOCKS = [(f"{name}:{line}", lang, code, skip) for name in READMES
          for line, lang, code, skip in readme_blocks((REPO / name).read_text(encoding="utf-8"))
          if lang in ("bash", "sh", "python")]


def test_readme_has_runnable_blocks_and_skips_only_installation():
    assert (BIN / "swse-opt").is_file(), "the swse-opt console script of this environment"
    run = [b for b in BLOCKS if not b[3]]
    assert sum(b[1] == "python" for b in run) >= 3 and sum(b[1] == "bash" for b in run) >= 2
    for line, _, code, skipped in BLOCKS:
        if skipped:
            assert any(s in code for s in _MAY_SKIP), f"{line}: skipped block {code!r}"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("readme") / "my-swse"
    shutil.copytree(REPO / "examples", d)      # the tour's `cp -r examples my-swse`
    return d


def _env() -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    env["MPLBACKEND"] = "Agg"
    env.pop("PYTHONPATH", None)
    return env


def _outputs(code: str) -> list[str]:
    """Files a shell block says it writes (``--out``, ``--events``, ``--plot``)."""
    files = []
    for ln in code.splitlines():
        words = shlex.split(ln, comments=True)
        files += [b for a, b in zip(words[:-1], words[1:], strict=True)
                  if a in ("--out", "--events", "--plot")]
    return files


@pytest.mark.slow
@pytest.mark.parametrize("block", [b for b in BLOCKS if not b[3]],
                         ids=[f"{b[0]}-{b[1]}" for b in BLOCKS if not b[3]])
def test_readme_block_runs(block, workdir):
    line, lang, code, _ = block
    cmd = (["bash", "-e", "-o", "pipefail", "-c", code] if lang in ("bash", "sh")
           else [sys.executable, "-c", code])
    done = subprocess.run(cmd, cwd=workdir, env=_env(), capture_output=True, text=True)
    assert done.returncode == 0, (f"{line} ({lang}) failed:\n{code}\n"
                                  f"stdout:\n{done.stdout[-2000:]}\nstderr:\n{done.stderr[-3000:]}")
    for f in _outputs(code):
        assert (workdir / f).is_file() and (workdir / f).stat().st_size > 0, f
