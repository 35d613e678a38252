"""The import graph of the package ``hydrocosim``: no cycle between its modules, counting the
imports inside functions (which Python resolves late, so a cycle through them shows only when a
rarely taken path runs), and the layers (the physics imports nothing above it, the generic
master nothing of the hydropower unit).

The graph is read from the sources (an AST walk over every ``import`` and ``from ... import``,
at any depth, ``if TYPE_CHECKING:`` blocks left out: they never run). A module's edges go to the
modules it names; ``from package import name`` goes to ``package.name`` where that is a module,
else to the package. A package's ``__init__`` is the package's own node.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = {"hydrocosim": ROOT / "orchestrator", "hydrocosim.fmus": ROOT / "fmus"}
"""Package -> its folder (pyproject.toml's package-dir)."""


def modules() -> dict[str, Path]:
    """Every module of hydrocosim by its dotted name."""
    out: dict[str, Path] = {}
    for package, folder in SOURCES.items():
        for path in sorted(folder.rglob("*.py")):
            rel = path.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([package, *parts])
            if package == "hydrocosim" and parts[:1] == ["fmus"]:
                continue
            out[name] = path
    return out


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _type_checking_block(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")
    )


def _imports(tree: ast.AST) -> Iterator[ast.Import | ast.ImportFrom]:
    """Every import statement at any depth, outside ``if TYPE_CHECKING:``."""
    stack = [tree]
    while stack:
        node = stack.pop()
        for child in ast.iter_child_nodes(node):
            if _type_checking_block(child):
                stack.extend(getattr(child, "orelse", []))
                continue
            if isinstance(child, ast.Import | ast.ImportFrom):
                yield child
            stack.append(child)


def import_graph() -> dict[str, set[str]]:
    """Module -> the hydrocosim modules it imports (at module level or in a function)."""
    mods = modules()
    graph: dict[str, set[str]] = {name: set() for name in mods}
    for name, path in mods.items():
        package = name if _is_package(path) else name.rpartition(".")[0]
        for node in _imports(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - (node.level - 1)]
                    base = ".".join([*anchor, *([base] if base else [])])
                targets = [
                    f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names
                ]
            for target in targets:
                while target and target not in mods:  # a name inside a module: the module
                    target = target.rpartition(".")[0]
                if target.startswith("hydrocosim") and target != name:
                    graph[name].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def _packages_of(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The graph between modules with a package's ``__init__`` left out: importing
    ``hydrocosim.x.y`` runs ``hydrocosim/__init__`` first, but that is Python's order of
    initialisation, not a dependency of the modules on each other."""
    mods = modules()
    inits = {n for n, p in mods.items() if _is_package(p)}
    return {m: {t for t in ts if t not in inits} for m, ts in graph.items() if m not in inits}


def test_the_graph_sees_imports_inside_functions():
    """The walk finds an import a function makes (the API imports the SSP run inside run)."""
    graph = import_graph()
    assert "hydrocosim.interop.run" in graph["hydrocosim.api"]
    assert "hydrocosim.cosim.connections" in graph["hydrocosim.unit.interface"]
    assert len(graph) > 120


ALLOWED_CYCLES: list[list[str]] = [
    # validate_scenario (any scenario file) hands a plant's data to PlantScenario, a subclass of
    # Scenario: one import inside validate_scenario
    ["hydrocosim.unit.plant_scenario", "hydrocosim.unit.scenario"],
]
"""Cycles between modules that are allowed, each with its reason: a generic entry point that
hands the plant's case to the module specialising it, by one import inside the function."""


def test_the_import_graph_of_the_modules_has_no_cycle():
    assert cycles(_packages_of(import_graph())) == ALLOWED_CYCLES


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]


def test_the_physics_imports_nothing_above_it_and_the_master_nothing_of_the_unit():
    graph = import_graph()
    for module, targets in graph.items():
        if module.startswith("hydrocosim.fmus.physics"):
            assert all(t.startswith("hydrocosim.fmus.physics") for t in targets), module
        if module.startswith("hydrocosim.cosim"):  # besides the package's errors and signals
            generic = ("hydrocosim.cosim", "hydrocosim.errors", "hydrocosim.signals")
            assert all(t.startswith(generic) for t in targets), module
