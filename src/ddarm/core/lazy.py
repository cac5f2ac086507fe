"""A package's public names, imported when first used (PEP 562): ``import ddarm.plant`` costs
nothing until a name of it is read, so that a command that needs one module of a package
(``ddarm schema``, ``ddarm list``) does not import the package's every module and their
libraries (MuJoCo, Pinocchio, numba)."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import Any


def exports(
    package: str, names: dict[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of ``package`` whose public ``names`` (name -> the
    module that defines it) are imported on first use, then kept in the package."""

    def module_getattr(name: str) -> Any:
        module = names.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)
        return value

    def module_dir() -> list[str]:
        return sorted(names)

    return module_getattr, module_dir
