"""Imports inside functions (issue 26, part 4): an import statement sits inside a function only
when it defers a heavy optional dependency that the module would not load otherwise, and it
says so in a ``# lazy: ...`` comment naming that dependency.

Everything else (the standard library, numpy, rich, pydantic, ddarm's own light modules) is
imported at module level, where a reader looks for it and where the cycle test sees it.

"Heavy" is the list below. An import of one of ddarm's own modules counts as deferring a heavy
dependency when that module, counting its module-level imports transitively (packages'
``__init__`` included), loads a heavy dependency the importing module does not already load.
"""

from __future__ import annotations

import ast
from functools import cache

import test_imports

#: Dependencies worth deferring: each costs a large share of a second (or more) to import, and
#: some commands never need them. (numba is the compiled kernels; control is python-control;
#: rosbags, the extra ddarm[ros], and pyarrow are what the exports to a bag and Parquet need.)
HEAVY = frozenset(
    {
        "matplotlib",
        "rerun",
        "rerun_cli",
        "rerun_notebook",
        "ray",
        "gymnasium",
        "scipy",
        "control",
        "mujoco",
        "pinocchio",
        "numba",
        "rosbags",
        "pyarrow",
    }
)


#: every module of ddarm by its dotted name, walked once
modules = cache(test_imports.modules)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _resolve(module: str, node: ast.ImportFrom) -> str:
    """The absolute name of a ``from`` import's module (relative ones resolved)."""
    if node.level == 0:
        return node.module or ""
    path = modules()[module]
    base = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


@cache
def _package_names(package: str) -> dict[str, str]:
    """A package's names and the modules defining them, as its ``__init__`` imports them (a
    lazy package, :mod:`ddarm.core.lazy`, lists them under ``TYPE_CHECKING``)."""
    path = modules().get(package)
    if path is None or path.name != "__init__.py":
        return {}
    names = {}
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.update({a.asname or a.name: node.module for a in node.names})
    return names


def _targets(module: str, node: ast.Import | ast.ImportFrom) -> list[str]:
    """The modules an import statement loads: for ``from p import m``, ``p.m`` if it is a
    module, else the module of ``p`` that defines ``m`` (``p`` too)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = _resolve(module, node)
    known = modules()
    out = []
    for a in node.names:
        if f"{base}.{a.name}" in known:
            out.append(f"{base}.{a.name}")
        else:
            out.append(base)
            defined = _package_names(base).get(a.name)
            if defined is not None and defined != base:
                out.append(defined)
    return out


def _top_level_imports(module: str) -> list[str]:
    """What a module imports when it is imported: statements outside functions and outside
    ``if TYPE_CHECKING:``."""
    tree = ast.parse(modules()[module].read_text(encoding="utf-8"))
    found: list[str] = []

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, ast.Import | ast.ImportFrom):
                found.extend(_targets(module, node))
            elif isinstance(node, ast.If):
                if not _is_type_checking(node):
                    visit(node.body)
                visit(node.orelse)
            elif isinstance(node, ast.Try):
                visit(node.body)
                for handler in node.handlers:
                    visit(handler.body)
                visit(node.orelse)
                visit(node.finalbody)
            elif isinstance(node, ast.With):
                visit(node.body)
            # functions and classes' methods run later; class bodies run now
            elif isinstance(node, ast.ClassDef):
                visit([n for n in node.body if not isinstance(n, ast.FunctionDef)])

    visit(tree.body)
    return found


def _own(name: str) -> str | None:
    known = modules()
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def _heavy_name(target: str) -> str:
    """The heavy dependency an import loads: the package, or for scipy its subpackage (each
    is imported on its own: ``scipy.signal`` is the cost, not ``scipy``)."""
    parts = target.split(".")
    return ".".join(parts[:2]) if parts[0] == "scipy" and len(parts) > 1 else parts[0]


@cache
def heavy_loaded(module: str) -> frozenset[str]:
    """The heavy dependencies importing ``module`` loads (its packages' ``__init__`` too)."""
    seen: set[str] = set()
    heavy: set[str] = set()
    todo = [module]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        parent = m.rpartition(".")[0]
        if parent:
            todo.append(parent)
        for target in _top_level_imports(m):
            own = _own(target) if target.split(".")[0] == "ddarm" else None
            if own is not None:
                todo.append(own)
            elif target.split(".")[0] in HEAVY:
                heavy.add(_heavy_name(target))
    return frozenset(heavy)


def in_function_imports() -> list[tuple[str, int, list[str], str]]:
    """Each import inside a function: (module, line, modules loaded, its ``# lazy:`` text)."""
    out = []
    for module, path in sorted(modules().items()):
        lines = path.read_text(encoding="utf-8").splitlines()
        tree = ast.parse("\n".join(lines))
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for node in ast.walk(fn):
                if isinstance(node, ast.Import | ast.ImportFrom):
                    # the import's line and the comment lines right above it, or above the
                    # run of one-line imports it ends (one comment may speak for a group)
                    above, i = [], node.lineno - 2
                    while i >= 0 and lines[i].lstrip().startswith(("from ", "import ")):
                        i -= 1
                    while i >= 0 and lines[i].lstrip().startswith("#"):
                        above.insert(0, lines[i].strip())
                        i -= 1
                    near = " ".join([*above, lines[node.lineno - 1]])
                    note = near.partition("# lazy:")[2].strip() if "# lazy:" in near else ""
                    out.append((module, node.lineno, _targets(module, node), note))
    # a nested function's import is found from its outer function too
    return sorted(set((m, n, tuple(t), note) for m, n, t, note in out))  # type: ignore[misc]


def deferred(module: str, target: str) -> frozenset[str]:
    """The heavy dependencies that importing ``target`` inside ``module``'s function defers."""
    mine = heavy_loaded(module)
    root = target.split(".")[0]
    if root == "ddarm":
        own = _own(target)
        return frozenset() if own is None else heavy_loaded(own) - mine
    return frozenset({_heavy_name(target)}) - mine if root in HEAVY else frozenset()


def test_the_walker_sees_what_a_module_loads():
    """run.loop loads MuJoCo at import; the CLI's application does not; viz.plots loads
    matplotlib (so the checks below can fail)."""
    assert "mujoco" in heavy_loaded("ddarm.run.loop")
    assert "matplotlib" in heavy_loaded("ddarm.viz.plots")
    assert heavy_loaded("ddarm.cli.app") == frozenset()
    assert deferred("ddarm.cli.app", "ddarm.run.loop") >= {"mujoco"}
    assert deferred("ddarm.run.loop", "json") == frozenset()
    assert deferred("ddarm.results.metrics", "scipy.signal") == {"scipy.signal"}


def test_imports_inside_functions_defer_a_heavy_dependency_and_say_so():
    """Every import inside a function defers a heavy dependency and names it in its
    ``# lazy:`` comment; any other belongs at the module's top."""
    wrong = []
    for module, line, targets, note in in_function_imports():
        heavy = set().union(*(deferred(module, t) for t in targets))
        if not heavy:
            wrong.append(f"{module}:{line} imports {', '.join(targets)}: move it to the top")
        elif not any(h.split(".")[0] in note.lower() for h in heavy):
            wrong.append(f"{module}:{line} defers {sorted(heavy)}: say so in '# lazy: ...'")
    assert wrong == [], "\n".join(wrong)
