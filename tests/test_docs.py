"""Documentation that cannot drift: generated reference files, module paths, cited sources."""

import importlib
import re
from pathlib import Path

import pytest

from swse_opt import params as sp
from swse_opt.docs import parameters_markdown

REPO = Path(__file__).resolve().parents[1]


def test_parameters_md_is_generated_from_the_schema():
    """docs/parameters.md equals what the code generates; after a schema change run
    ``python -m swse_opt.docs`` and commit the file."""
    assert (REPO / "docs" / "parameters.md").read_text(encoding="utf-8") == parameters_markdown(), (
        "docs/parameters.md is out of date: run `python -m swse_opt.docs`")


def test_parameters_md_lists_every_key_with_its_unit_and_meaning():
    text = parameters_markdown()
    sections = dict(sp._SECTIONS)
    sections.update({f"{s}.{k}": c for (s, k), c in sp._SUBSECTIONS.items()})
    sections.update(getattr(sp, "_OPTIONAL_SECTIONS", {}))
    for name, cls in sections.items():
        block = text.split(f"## `[{name}]`", 1)[1].split("\n## ", 1)[0]
        for f in cls.__dataclass_fields__.values():
            row = [ln for ln in block.splitlines() if ln.startswith(f"| `{f.name}` |")]
            assert len(row) == 1, (name, f.name)
            cells = [c.strip() for c in row[0].split("|")[1:-1]]
            if "unit" in f.metadata:
                assert cells[2] == f"`{f.metadata['unit']}`", (name, f.name)
            assert cells[5], f"[{name}] {f.name}: no meaning (give the field a doc=...)"


def test_generator_writes_the_file(tmp_path):
    from swse_opt.docs import main

    assert main([str(tmp_path)]) == 0
    assert (tmp_path / "parameters.md").read_text(encoding="utf-8") == parameters_markdown()


_MODULE_REF = re.compile(r"`(swse_opt(?:\.\w+)+)`(?::\s*((?:`(?!swse_opt)[^`]+`(?:, |; | and )?)+))?")


def test_equations_md_names_modules_and_functions_that_exist():
    text = (REPO / "docs" / "equations.md").read_text(encoding="utf-8")
    found = 0
    for m in _MODULE_REF.finditer(text):
        mod = importlib.import_module(m.group(1))
        for name in re.findall(r"`(\w+)", m.group(2) or ""):
            assert hasattr(mod, name), f"{m.group(1)}.{name} named in docs/equations.md"
            found += 1
    assert found > 40


_FORBIDDEN = re.compile(r"ref-facts|reference[- ]facts|control[- ]facts|scheduling-facts|"
                        r"\.\./shared|/work/shared|\bbrief\b|facts §", re.IGNORECASE)


def _shipped_files():
    """Every file a user gets: the package, data, docs, examples, and the tests and benchmarks
    (this file excepted: it holds the list of forbidden strings)."""
    for d in ("models", "docs", "swse_opt", "notebooks", "examples", "tests", "benchmarks"):
        for p in sorted((REPO / d).rglob("*")):
            if p.is_file() and p.suffix in {".toml", ".md", ".py", ".ipynb", ".csv", ".txt"} \
                    and p.resolve() != Path(__file__).resolve():
                yield p
    yield REPO / "README.md"


def test_shipped_files_cite_only_what_a_user_can_find():
    """No shipped file points at project-internal notes (the facts files, the brief): sources
    are publications, data sets or documents a user can find."""
    bad = [f"{p.relative_to(REPO)}:{i}: {line.strip()[:100]}"
           for p in _shipped_files()
           for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
           if _FORBIDDEN.search(line)]
    assert not bad, "\n".join(bad)


def test_example_wind_csv_is_what_its_script_makes(tmp_path):
    """examples/measured.csv is reproducible: its script writes it again byte for byte, and the
    CSV reader takes its irregular steps and dropouts."""
    import runpy

    from swse_opt.wind import load_wind_csv

    script = runpy.run_path(str(REPO / "examples" / "make_wind_csv.py"))
    out = script["main"](tmp_path / "measured.csv")
    assert out.read_bytes() == (REPO / "examples" / "measured.csv").read_bytes()
    w = load_wind_csv(out)
    dt = w.t_s[1:] - w.t_s[:-1]
    assert w.t_s[0] == 0.0 and w.t_s[-1] == 120.0
    assert dt.min() < 0.25 < dt.max() and dt.max() > 1.0      # jitter and the two dropouts
    assert 10.0 < w.v_mps.mean() < 12.0


def test_example_plant_and_scenario_load():
    """The examples are valid files: the plant overrides only what it says, the scenario's paths
    resolve from its own folder."""
    import swse_opt

    base = swse_opt.load_params("paper-1p5mw")
    mine = swse_opt.load_params(REPO / "examples" / "my_plant.toml")
    assert mine.electrolyzer.P_rated == 1.2e6 and mine.turbine.rho == pytest.approx(1.1673)
    assert mine.dfig == base.dfig and mine.drivetrain == base.drivetrain
    sc = swse_opt.load_scenario(REPO / "examples" / "my_scenario.toml")
    assert sc.ramp_limit and sc.wind.t_s[-1] == 120.0
    assert swse_opt.load_params(sc.params).electrolyzer.P_rated == 1.2e6   # from any folder
