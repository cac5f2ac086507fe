"""Where the modules of ddarm's earlier layout went (a package per layer, issue 26), and the
aliases that keep each old path importable, with a :class:`MovedWarning`, for one release.

``import ddarm.loop`` (or ``from ddarm import loop``) gives the module ``ddarm.run.loop``
itself, not a copy: its names, its state and its ``isinstance`` checks are the same.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from collections.abc import Callable
from types import ModuleType
from typing import Any

#: old module path -> where it lives now
MODULES: dict[str, str] = {
    "ddarm.names": "ddarm.core.names",
    "ddarm.units": "ddarm.core.units",
    "ddarm.jsonsafe": "ddarm.core.jsonsafe",
    "ddarm.paths": "ddarm.core.paths",
    "ddarm.toollogs": "ddarm.core.toollogs",
    "ddarm.faults": "ddarm.plant.faults",
    "ddarm.adaptive": "ddarm.control.adaptive",
    "ddarm.estimation": "ddarm.control.estimation",
    "ddarm.loop": "ddarm.run.loop",
    "ddarm.reference": "ddarm.run.reference",
    "ddarm.runlog": "ddarm.results.runlog",
    "ddarm.ringdown": "ddarm.results.ringdown",
    "ddarm.outputs": "ddarm.results.outputs",
    "ddarm.checkpoint": "ddarm.results.checkpoint",
    "ddarm.sweep": "ddarm.batch.sweep",
    "ddarm.stability_map": "ddarm.batch.stability_map",
    "ddarm.robustness": "ddarm.batch.robustness",
    "ddarm.cluster": "ddarm.batch.cluster",
    "ddarm.analysis.analyze": "ddarm.studies.analyze",
    "ddarm.analysis.identify": "ddarm.studies.identify",
    "ddarm.analysis.linearize": "ddarm.studies.linearize",
    "ddarm.analysis.convergence": "ddarm.studies.convergence",
    "ddarm.analysis.presets": "ddarm.run.plant_params",
    "ddarm.gym": "ddarm.integrations.gym",
    "ddarm.scenario.planar": "ddarm.planar.scenario",
    "ddarm.scenario.reference": "ddarm.scenario.schema_reference",
    "ddarm.cli.reference": "ddarm.cli.docs_reference",
}


#: Old modules that were split by job: besides the module at their new path (above), the
#: names they held now live in these too; the old path finds a name in any of them.
SPLIT: dict[str, tuple[str, ...]] = {
    "ddarm.runlog": ("ddarm.results.recorder", "ddarm.results.metrics", "ddarm.results.provenance"),
    "ddarm.checkpoint": ("ddarm.run.checkpointing", "ddarm.run.recover", "ddarm.run.folder"),
    "ddarm.sweep": ("ddarm.batch.jobs", "ddarm.batch.rows"),
    "ddarm.analysis.presets": ("ddarm.run.models",),
}


class MovedWarning(FutureWarning):
    """An old module path of ddarm was imported: it works for this release, then goes."""


class _Alias(importlib.abc.Loader):
    """Loads an old path as the module at its new one (the loaded module replaces itself in
    ``sys.modules``, as the import system allows)."""

    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return None

    def exec_module(self, module: ModuleType) -> None:
        old = module.__name__
        homes = (self.new, *SPLIT.get(old, ()))
        warnings.warn(
            f"{old} moved to {' and '.join(homes)}; the old path goes in the next release",
            MovedWarning,
            stacklevel=2,
        )
        if len(homes) == 1:
            sys.modules[old] = importlib.import_module(self.new)
            return
        # split by job: a module of its own that finds each name in its new home
        modules = [importlib.import_module(h) for h in homes]
        names: dict[str, Any] = {}
        for m in reversed(modules):  # the first home wins a name two of them hold
            names.update({k: v for k, v in vars(m).items() if not k.startswith("__")})
        module.__dict__.update(names)
        module.__doc__ = f"Moved: {', '.join(homes)}."


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(
        self, fullname: str, path: object = None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        new = MODULES.get(fullname)
        if new is None:
            return None
        return importlib.util.spec_from_loader(fullname, _Alias(new))


def install() -> None:
    """Let the old paths be imported (once per process; ``import ddarm`` calls it)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())  # before the path: a stale old file never wins


def moved_names(owner: str, names: dict[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``owner`` whose ``names`` (name -> the module that holds it
    now) still resolve, with a :class:`MovedWarning`."""

    def module_getattr(name: str) -> Any:
        new = names.get(name)
        if new is None:
            raise AttributeError(f"module {owner!r} has no attribute {name!r}")
        warnings.warn(
            f"{owner}.{name} moved to {new}.{name}; the old path goes in the next release",
            MovedWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module(new), name)

    return module_getattr
