"""The layout by layers (issue 26): every module of ``ddarm`` is a node and every import
statement in it, at module level, inside a function or under ``TYPE_CHECKING``, is an edge.

- the packages form layers, and an import only points down (or within its own package);
- no two modules import each other, directly or round a cycle;
- no module imports another's private name (``from x import _y``);
- every module of the earlier layout still imports, as the module at its new path, with a
  :class:`~ddarm.core.moved.MovedWarning`.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import re
import sys
import warnings
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "ddarm"

#: The layers, from the bottom: a package imports only those below it (and itself). The
#: package root (the public API) and ``__main__`` sit above them all.
LAYERS: list[set[str]] = [
    {"core", "errors"},
    {"potentials"},
    {"plant"},
    {"dynamics"},
    {"sensing"},
    {"control"},
    {"analysis"},
    {"scenario"},
    {"results"},
    {"planar"},
    {"viz"},
    {"run"},
    {"batch"},
    {"studies"},
    {"integrations"},
    {"reproduce"},
    {"cli"},
]


def modules() -> dict[str, Path]:
    """Every module of ddarm by its dotted name (a package by its ``__init__``)."""
    out = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(SRC).with_suffix("")
        if "data" in rel.parts:
            continue
        out[".".join(rel.parts).removesuffix(".__init__")] = path
    return out


def _owner(name: str, known: dict[str, Path]) -> str | None:
    """The module of ddarm that ``name`` (a module or a name in one) belongs to."""
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def imports(known: dict[str, Path]) -> dict[str, list[tuple[str, str, int]]]:
    """Per module, each (module imported, name imported or '', line) of ddarm's own."""
    out: dict[str, list[tuple[str, str, int]]] = {}
    for module, path in known.items():
        edges = out.setdefault(module, [])
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                edges += [
                    (a.name, "", node.lineno) for a in node.names if a.name.startswith("ddarm")
                ]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                if node.module.split(".")[0] != "ddarm":
                    continue
                for a in node.names:
                    sub = f"{node.module}.{a.name}"
                    edges.append((sub, "", node.lineno) if sub in known else
                                 (node.module, a.name, node.lineno))  # fmt: skip
    return out


def module_graph() -> dict[str, set[str]]:
    known = modules()
    graph: dict[str, set[str]] = {}
    for module, edges in imports(known).items():
        graph[module] = set()
        for target, _, _ in edges:
            owner = _owner(target, known)
            if owner is not None and owner != module and module != "ddarm":
                graph[module].add(owner)
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """The graph's strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def _package(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def test_the_cycle_finder_finds_a_cycle():
    """The cycle finder finds a three-module cycle and leaves a tail out (so the next test
    can fail)."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert strongly_connected(graph) == [["a", "b", "c"]]


def test_no_import_cycles_among_modules():
    """No module imports another that imports it back, directly or round a cycle, counting
    every import statement (lazy and type-only ones too)."""
    graph = module_graph()
    assert {"ddarm.run.loop", "ddarm.results.runlog", "ddarm.control.registry"} <= set(graph)
    assert strongly_connected(graph) == []


def test_every_package_is_in_a_layer():
    """Each package (and loose module) under ddarm/ is placed in a layer."""
    placed = set().union(*LAYERS) | {"__init__", "__main__"}
    found = {p.stem if p.is_file() else p.name for p in PKG.iterdir()
             if (p.is_dir() and (p / "__init__.py").is_file()) or p.suffix == ".py"}  # fmt: skip
    assert found <= placed, f"place in LAYERS: {sorted(found - placed)}"


def test_imports_only_point_down():
    """A module imports only from its own package or from a layer below its own."""
    level = {p: i for i, layer in enumerate(LAYERS) for p in layer}
    known = modules()
    upward = []
    for module, edges in imports(known).items():
        me = _package(module)
        if me is None or me == "__main__":
            continue
        for target, _, line in edges:
            other = _package(target)
            if other is None or other == me:
                continue
            if level[other] > level[me] or (level[other] == level[me] and other != me
                                            and {me, other} != {"core", "errors"}):  # fmt: skip
                upward.append(f"{module}:{line} imports {target}")
    assert upward == []


def test_no_private_name_crosses_a_module():
    """No module imports a name another module keeps private (``from x import _y``)."""
    known = modules()
    crossing = [
        f"{module}:{line} imports {name} from {target}"
        for module, edges in imports(known).items()
        for target, name, line in edges
        if name.startswith("_") and not name.startswith("__")
    ]
    assert crossing == []


def test_the_finders_see_a_cycle_and_a_private_import(tmp_path, monkeypatch):
    """On a package of two modules that import each other's private names lazily, the
    walkers find the cycle and both private imports."""
    pkg = tmp_path / "ddarm"
    (pkg / "x").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "x" / "__init__.py").write_text("")
    (pkg / "x" / "a.py").write_text("def f():\n    from ddarm.x.b import _g\n")
    typed = "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ddarm.x.a import _h\n"
    (pkg / "x" / "b.py").write_text(typed)
    monkeypatch.setattr(sys.modules[__name__], "SRC", tmp_path)
    monkeypatch.setattr(sys.modules[__name__], "PKG", pkg)
    assert strongly_connected(module_graph()) == [["ddarm.x.a", "ddarm.x.b"]]
    names = sorted(n for e in imports(modules()).values() for _, n, _ in e if n)
    assert names == ["_g", "_h"]


def _moved() -> dict[str, str]:
    from ddarm.core.moved import MODULES

    return MODULES


@pytest.mark.parametrize("old", sorted(_moved()))
def test_an_old_module_path_still_imports_with_a_warning(old):
    """Each module of the earlier layout imports, as the very module at its new path, and
    warns that it moved."""
    from ddarm.core.moved import SPLIT, MovedWarning

    new = _moved()[old]
    sys.modules.pop(old, None)
    with pytest.warns(MovedWarning, match=f"{old} moved to {new}"):
        module = importlib.import_module(old)
    if old not in SPLIT:
        assert module is importlib.import_module(new)
        assert module.__name__ == new and module.__spec__.name == new
        return
    for home in (new, *SPLIT[old]):  # split by job: every name of every new home is there
        mod = importlib.import_module(home)
        for name in (n for n in vars(mod) if not n.startswith("_")):
            assert hasattr(module, name), f"{old}.{name}"


def test_the_names_of_a_split_module_import_from_its_old_path():
    """What ``from ddarm.runlog import …``, ``from ddarm.checkpoint import …``,
    ``from ddarm.sweep import …``, ``from ddarm.analysis.sampled import sampled_loop`` and
    ``from ddarm.scenario.load import …`` imported still imports, with a warning, as the very
    objects at their new homes."""
    from ddarm.batch.rows import Row
    from ddarm.core.moved import MovedWarning
    from ddarm.results.metrics import compute_metrics
    from ddarm.run.models import sampled_loop
    from ddarm.run.recover import recover
    from ddarm.scenario.overrides import parse_override

    for old in ("ddarm.runlog", "ddarm.checkpoint", "ddarm.sweep"):
        sys.modules.pop(old, None)
    with pytest.warns(MovedWarning):
        from ddarm.runlog import compute_metrics as old_metrics
    with pytest.warns(MovedWarning):
        from ddarm.checkpoint import recover as old_recover
    with pytest.warns(MovedWarning):
        from ddarm.sweep import Row as OldRow
    with pytest.warns(MovedWarning):
        from ddarm.analysis.sampled import sampled_loop as old_sampled
    with pytest.warns(MovedWarning):
        from ddarm.scenario.load import parse_override as old_parse
    assert old_metrics is compute_metrics and old_recover is recover and OldRow is Row
    assert old_sampled is sampled_loop and old_parse is parse_override


def test_a_moved_name_still_resolves_with_a_warning():
    """A name a package re-exported before it moved (ddarm.scenario.load_planar_scenario)
    resolves to the same object, with a warning; an unknown one is an AttributeError."""
    import ddarm.planar
    import ddarm.scenario
    from ddarm.core.moved import MovedWarning

    with pytest.warns(MovedWarning, match="ddarm.planar"):
        found = ddarm.scenario.load_planar_scenario
    assert found is ddarm.planar.load_planar_scenario
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(AttributeError):
            _ = ddarm.scenario.no_such_name


def test_the_docs_layout_table_names_every_package_in_layer_order():
    """docs/index.md's layout table has a row for every package of ddarm, in the order of
    the layers (a reader takes the table for the import rule)."""
    table = (SRC.parent / "docs" / "index.md").read_text(encoding="utf-8")
    rows = [line for line in table.splitlines() if line.startswith("| `src/ddarm/")]
    named = [r.split("`")[1].removeprefix("src/ddarm/") for r in rows]
    packages = [p for layer in LAYERS for p in sorted(layer) if (PKG / p).is_dir()]
    assert [n for n in named if n in packages] == packages


#: Dotted names the docs show that are no Python path: the entry-point group of laws.
NOT_MODULES = {"ddarm.laws"}


def _doc_paths() -> set[str]:
    """Every dotted ``ddarm.…`` name the docs, the README and the examples show."""
    root = SRC.parent
    texts = [p.read_text(encoding="utf-8") for p in [*(root / "docs").rglob("*.md"),
             root / "README.md", *(root / "examples").glob("*.py")]]  # fmt: skip
    found: set[str] = set()
    for text in texts:
        for m in re.finditer(r"(?<![\w./-])ddarm(?:\.[A-Za-z_]\w*)+", text):
            found.add(m.group(0))
    return found


def test_every_path_the_docs_show_imports_without_a_warning():
    """Each ``ddarm.x.y`` the docs name is a module that imports (with no MovedWarning: the
    docs show the new paths) or a name in one."""
    broken = []
    for dotted in sorted(_doc_paths() - NOT_MODULES):
        parts = dotted.split(".")
        cut = len(parts)
        while cut > 1:
            try:
                if importlib.util.find_spec(".".join(parts[:cut])) is not None:
                    break
            except (ImportError, AttributeError, ValueError):
                pass
            cut -= 1
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                obj: object = importlib.import_module(".".join(parts[:cut]))
                for name in parts[cut:]:
                    obj = getattr(obj, name)
            except (ImportError, AttributeError, Warning) as exc:
                broken.append(f"{dotted}: {type(exc).__name__}: {exc}")
    assert broken == []
