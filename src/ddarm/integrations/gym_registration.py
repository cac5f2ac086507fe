"""The gymnasium ids of ddarm's tasks, registered by ``import ddarm`` without importing
gymnasium (a large share of a second) where the program does not.

gymnasium 1.x has no plugin entry points (0.26-0.29's ``gymnasium.envs`` group and its
``load_plugin_envs`` were removed in 1.0), so a package registers its ids when it is imported.
``import ddarm`` calls :func:`install`: with gymnasium already imported the ids are
registered at once; otherwise a one-shot import hook registers them right after gymnasium's
own import, whichever comes first. Either way ``gymnasium.make("ddarm/Insert-v0")`` works
after ``import ddarm``, and the entry points are strings: the environments' modules (MuJoCo,
Pinocchio, numba) load only at ``make``. ``gymnasium.make("ddarm:ddarm/Insert-v0")`` imports
ddarm itself, gymnasium's form for a package not yet imported.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import sys
from types import ModuleType
from typing import Any

#: id -> the class gymnasium builds it from
ENVIRONMENTS: dict[str, str] = {
    "ddarm/Force-v0": "ddarm.integrations.gym:DdarmForceEnv",
    "ddarm/Slide-v0": "ddarm.integrations.gym_tasks:DdarmSlideEnv",
    "ddarm/Insert-v0": "ddarm.integrations.gym_tasks:DdarmInsertEnv",
}


def register_envs() -> None:
    """Register :data:`ENVIRONMENTS` with gymnasium (those it does not know yet)."""
    # lazy: gymnasium, the optional extra, imported only by a program that imports it
    import gymnasium

    for env_id, entry_point in ENVIRONMENTS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point)


class _RegisterAfter(importlib.abc.Loader):
    """gymnasium's own loader, which registers ddarm's ids once it has run."""

    def __init__(self, loader: importlib.abc.Loader) -> None:
        self._loader = loader

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self._loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self._loader.exec_module(module)
        register_envs()

    def __getattr__(self, name: str) -> Any:  # the rest of the loader's interface
        return getattr(self._loader, name)


class _Finder(importlib.abc.MetaPathFinder):
    """Finds nothing itself: it wraps the loader the other finders give gymnasium, once."""

    def find_spec(
        self, fullname: str, path: object = None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname != "gymnasium":
            return None
        sys.meta_path.remove(self)  # one shot: the search below, and every later one, skips it
        spec = importlib.util.find_spec(fullname)
        if spec is not None and spec.loader is not None:
            spec.loader = _RegisterAfter(spec.loader)
        return spec


def install() -> None:
    """Register the ids now if gymnasium is imported, else when it is (``import ddarm``)."""
    if sys.modules.get("gymnasium") is not None:
        register_envs()
    elif "gymnasium" not in sys.modules and not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())
