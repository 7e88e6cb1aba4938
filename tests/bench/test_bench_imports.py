"""The bench package's own import graph has no cycle, and a suite is a plugin.

Every ``import`` of a ``hinav.bench`` module inside ``hinav.bench`` (module-level,
function-level and ``TYPE_CHECKING`` ones alike) is an edge; the graph must be acyclic.
``from hinav.bench.suites import smoke`` is an edge to the module ``hinav.bench.suites.smoke``
(not to the package), as Python resolves it. The report and the figures must not name a
suite: they ask the suite for its section, comparisons and figures.
"""

from __future__ import annotations

import ast
from pathlib import Path

import hinav.bench

ROOT = Path(hinav.bench.__file__).parent
PACKAGE = "hinav.bench"


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module(p): p for p in sorted(ROOT.rglob("*.py"))}


def _edges(name: str, path: Path) -> set[str]:
    is_pkg = path.name == "__init__.py"
    package = name.split(".") if is_pkg else name.split(".")[:-1]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join([*base, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            for a in node.names:  # `from pkg import submodule` imports the submodule
                sub = f"{mod}.{a.name}"
                out.add(sub if sub in MODULES else mod)
    return {m for m in out if m in MODULES and m != name}


GRAPH = {name: _edges(name, path) for name, path in MODULES.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                return [*stack[stack.index(m) :], m]
            if m not in state and (found := visit(m)) is not None:
                return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (found := visit(n)) is not None:
            return found
    return None


def test_the_bench_import_graph_has_no_cycle() -> None:
    assert len(GRAPH) > 10
    assert _cycle(GRAPH) is None, " -> ".join(_cycle(GRAPH) or [])


def test_the_cycle_check_finds_a_cycle() -> None:
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_report_and_figures_do_not_name_a_suite() -> None:
    from hinav.bench.suites import SUITES

    for module in ("report.py", "figures.py", "measurements.py"):
        text = (ROOT / module).read_text()
        named = [n for n in SUITES.names() if f'"{n}"' in text]
        assert named == [], f"{module} branches on suite names {named}"


def test_every_suite_module_registers_a_suite() -> None:
    from hinav.bench.suites import SUITES

    modules = {p.stem for p in (ROOT / "suites").glob("*.py") if p.stem != "__init__"}
    registered = {SUITES.get(n).__class__.__module__ for n in SUITES.names()}
    assert registered == {"hinav.bench.suite"}
    names = {n.replace("-", "_") for n in SUITES.names()}
    assert modules <= names, modules - names
