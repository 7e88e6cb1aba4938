"""The architecture as a test: imports run one way, down the layers, and no file is huge.

The layers, bottom to top (README, "Architecture"). A module may import its own
package and any package of a lower layer; packages that share a layer do not import each
other (the base layer excepted). Function-level and ``TYPE_CHECKING`` imports count too.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

import hinav

ROOT = Path(hinav.__file__).parent

LAYERS: tuple[frozenset[str], ...] = (
    frozenset({"", "_types", "errors", "config", "registry", "data"}),  # base
    frozenset({"core"}),  # numpy geometry, models, paths, worlds, lidar
    frozenset({"io"}),  # file adapters: YAML, PGM maps, dataset CSVs, nav2 params
    frozenset({"interfaces"}),  # records between the layers, component registries
    frozenset({"planning"}),
    frozenset({"control"}),
    frozenset({"nav"}),  # the navigator, the safety layer
    frozenset({"scenario"}),  # the scenario schema, building a stack from it
    frozenset({"sim"}),
    frozenset({"viz"}),  # figures, animations, bags
    frozenset({"bench", "ros2", "gym"}),  # applications
    frozenset({"tune"}),  # parameter studies on the benchmark harness
    frozenset({"cli"}),
)
LAYER_OF = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}
MAX_LINES = 600


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[int, str]]:
    """``(line, module)`` of every ``hinav`` import in ``path``, relative ones resolved."""
    module = _module_name(path)
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                name = ".".join([*base, *([node.module] if node.module else [])])
            else:
                name = node.module or ""
            out.append((node.lineno, name))
    return [(line, name) for line, name in out if name.split(".")[0] == "hinav"]


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


SOURCES = sorted(ROOT.rglob("*.py"))


def test_every_package_has_a_layer() -> None:
    packages = {_package(_module_name(p)) for p in SOURCES}
    assert packages - set(LAYER_OF) == set(), "add new packages to LAYERS and the README"


def test_imports_run_down_the_layers() -> None:
    wrong: list[str] = []
    for path in SOURCES:
        src = _package(_module_name(path))
        for line, target in _imports(path):
            dst = _package(target)
            if dst == src:
                continue
            ls, ld = LAYER_OF[src], LAYER_OF[dst]
            if ld > ls or (ld == ls and ls != 0):
                wrong.append(f"{path.relative_to(ROOT.parent)}:{line}: {src} -> {target}")
    assert wrong == [], "imports against the layer order:\n" + "\n".join(wrong)


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_no_package_level_import_cycle() -> None:
    edges: dict[str, set[str]] = defaultdict(set)
    for path in SOURCES:
        src = _package(_module_name(path))
        edges[src] |= {_package(t) for _, t in _imports(path)} - {src}
    assert _cycles(edges) == []


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_source_file_is_over_600_lines(path: Path) -> None:
    lines = len(path.read_text().splitlines())
    assert lines <= MAX_LINES, f"{path.name} has {lines} lines: split it by responsibility"
