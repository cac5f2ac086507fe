"""No import cycles among ddarm's parts: each module and subpackage of ``ddarm`` (``loop``,
``runlog``, ``control``, ``scenario``, ``viz`` …) is a node, and every import statement in it,
at module level, inside a function or under ``TYPE_CHECKING``, is an edge. The package root
(the public API facade, which re-exports the others lazily) is left out."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "ddarm"


def _part(dotted: str) -> str | None:
    """The part of ddarm a dotted module name belongs to (``ddarm.control.hybrid`` -> control)."""
    parts = dotted.split(".")
    if parts[0] != "ddarm" or len(parts) < 2:
        return None
    return parts[1]


def _is_part(name: str) -> bool:
    return (PKG / name).is_dir() or (PKG / f"{name}.py").is_file()


def import_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(SRC).with_suffix("")
        module = ".".join(rel.parts).removesuffix(".__init__")
        me = _part(module)
        if me is None:
            continue
        edges = graph.setdefault(me, set())
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                if node.module == "ddarm":  # from ddarm import paths: a part, or the facade
                    targets = [f"ddarm.{a.name}" for a in node.names if _is_part(a.name)]
                else:
                    targets = [node.module]
            for t in targets:
                other = _part(t)
                if other is not None and other != me:
                    edges.add(other)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every elementary cycle's nodes, found by depth-first search (small graph)."""
    found: set[tuple[str, ...]] = set()

    def visit(start: str, node: str, path: list[str]) -> None:
        for nxt in graph.get(node, ()):
            if nxt == start:
                i = path.index(min(path))
                found.add(tuple(path[i:] + path[:i]))
            elif nxt not in path and nxt > start:
                visit(start, nxt, [*path, nxt])

    for n in sorted(graph):
        visit(n, n, [n])
    return sorted(list(c) for c in found)


def test_the_cycle_finder_finds_a_cycle():
    """The cycle finder finds a three-part cycle (so the next test can fail)."""
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles_among_ddarms_parts():
    """No two parts of ddarm import each other, directly or round a cycle."""
    graph = import_graph()
    assert {"loop", "runlog", "control", "scenario", "viz", "planar"} <= set(graph)
    assert cycles(graph) == []
