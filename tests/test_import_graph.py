"""The package has no import cycle.

The graph is read with ``ast`` from the source: every ``import`` statement, at module level or
inside a function (a function-level import can hide a cycle, it cannot remove one). Importing
each module in a fresh interpreter would not show a cycle: ``swse_opt/__init__.py`` and
``swse_opt/scheduling/__init__.py`` import most modules first, in an order that hides it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import swse_opt

ROOT = Path(swse_opt.__file__).parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path, modules: set[str]) -> set[str]:
    """swse_opt modules (in ``modules``) that the file at ``path`` imports, at any depth."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        out.update(t for t in targets if t in modules)
    out.discard(name)
    return out


def _graph(package: str) -> dict[str, set[str]]:
    files = {_module_name(f): f for f in (ROOT.parent / package.replace(".", "/")).rglob("*.py")}
    mods = set(files)
    return {m: _imports(f, mods) for m, f in files.items() if not f.name == "__init__.py"}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state and (c := visit(n)):
                return c
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (c := visit(m)):
            return c
    return None


def test_cycle_finder_finds_a_planted_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_import_graph_is_acyclic():
    g = _graph("swse_opt")
    assert "swse_opt.scheduling.scheduler" in g and g["swse_opt.scheduling.convex"]
    assert _cycle(g) is None, " -> ".join(_cycle(g))
    # the base class receives its fallback; it does not import the greedy scheduler
    assert "swse_opt.scheduling.greedy" not in g["swse_opt.scheduling.scheduler"]


def test_control_does_not_import_scheduling():
    g = _graph("swse_opt.control")
    assert not any(m.startswith("swse_opt.scheduling") for deps in g.values() for m in deps)
    assert not any(m.startswith("swse_opt.scheduling") for m in
                   _imports(ROOT / "components" / "rotor.py", set(_graph("swse_opt"))))
