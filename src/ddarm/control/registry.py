"""Finding a control law by its spec: one mechanism for the shipped laws and a user's.

A spec is one of:

- a shipped law's name (``integral``; :data:`SHIPPED`);
- the name a package registers in the entry-point group ``ddarm.laws``
  (``[project.entry-points."ddarm.laws"] my_pi = "my_pkg.laws:MyPI"``);
- ``package.module:Class``, imported;
- ``path/to/file.py:Class``, loaded from the file; a relative path resolves against the
  folder of the file that names it (a preset or scenario), else the current folder.

Whatever the door, the class must subclass :class:`~ddarm.control.controller.Controller` and
declare the contract (``law``, ``Gains``). :class:`LawRef` keeps what a run needs for its
provenance: a spec that finds the law again (in another process too: sweep workers), and the
SHA-256 of the source file it came from.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, is_dataclass
from functools import lru_cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from ddarm.control.catalog import ENTRY_POINT_GROUP, SHIPPED_LAWS
from ddarm.control.controller import Controller
from ddarm.dynamics import ArmModel
from ddarm.errors import InputError, UnknownNameError


class _Shipped(Mapping[str, type[Controller]]):
    """The laws ddarm ships, by name (:data:`ddarm.control.catalog.SHIPPED_LAWS`): a law's
    module is imported when it is first looked up."""

    def __getitem__(self, name: str) -> type[Controller]:
        where, _, cls = SHIPPED_LAWS[name][0].partition(":")
        try:
            law: type[Controller] = getattr(importlib.import_module(where), cls)
        except Exception as exc:  # a broken install: the law's own error, not a missing key
            raise LawError(f"law {name!r} ({where}:{cls}) cannot be imported: {exc}") from exc
        return law

    def __contains__(self, name: object) -> bool:
        return name in SHIPPED_LAWS

    def __iter__(self) -> Iterator[str]:
        return iter(SHIPPED_LAWS)

    def __len__(self) -> int:
        return len(SHIPPED_LAWS)


#: The laws ddarm ships, by name: the same registry and contract as a user's.
SHIPPED: Mapping[str, type[Controller]] = _Shipped()


class LawError(InputError):
    """A law spec that cannot be found, loaded, or that breaks the contract."""


@dataclass(frozen=True)
class LawRef:
    """A law found by its spec: the class and its provenance.

    ``spec`` finds the law again from any folder and process: a shipped or entry-point name,
    ``module:Class``, or an absolute ``/…/file.py:Class``.
    """

    spec: str
    cls: type[Controller]
    source_file: str | None
    source_sha256: str | None

    @property
    def name(self) -> str:
        return self.cls.law

    def __reduce__(self) -> tuple[Any, ...]:
        # by its spec, not its class: another process (a sweep worker, a cluster node) finds
        # the law again, and refuses a law file that is not the one this process ran
        return (_found_again, (self.spec, self.source_sha256))

    def provenance(self) -> dict[str, Any]:
        """What ``summary.json``, the scenario hash and the recording say of the law."""
        return {
            "spec": self.spec,
            "law": self.cls.law,
            "class": f"{self.cls.__module__}.{self.cls.__qualname__}",
            "source_sha256": self.source_sha256,
        }


def _found_again(spec: str, source_sha256: str | None) -> LawRef:
    """The law ``spec`` names, in this process, checked to be the code the sender ran."""
    ref = resolve_law(spec)
    if source_sha256 is not None and ref.source_sha256 != source_sha256:
        raise LawError(
            f"law {spec!r}: its source here ({ref.source_file}, SHA-256 "
            f"{str(ref.source_sha256)[:12]}…) is not the one the sweep was started with "
            f"({source_sha256[:12]}…): install or copy the same law on every worker"
        )
    return ref


def _sha256(path: str | None) -> str | None:
    if path is None:
        return None
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def check_contract(cls: Any, spec: str) -> type[Controller]:
    """``cls`` if it is a law that meets the contract, else a :class:`LawError` saying why."""
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        what = cls.__qualname__ if isinstance(cls, type) else repr(cls)
        raise LawError(f"law {spec!r}: {what} is not a subclass of ddarm.Controller")
    if inspect.isabstract(cls):
        raise LawError(f"law {spec!r}: {cls.__name__} is abstract (it must implement compute)")
    missing = [a for a in ("law", "Gains") if not hasattr(cls, a)]
    if missing:
        raise LawError(
            f"law {spec!r}: {cls.__name__} must declare the class attributes {', '.join(missing)}"
            " (see ddarm.Controller)"
        )
    if getattr(cls, "needs_simulation", False):
        raise LawError(
            f"law {spec!r}: {cls.__name__}.needs_simulation is gone: a law that schedules on the "
            "loop declares needs_loop_model and receives the model through bind_loop_model "
            "(ddarm.control.loop_model.LoopModel)"
        )
    if not is_dataclass(cls.Gains):
        raise LawError(f"law {spec!r}: {cls.__name__}.Gains must be a (frozen) dataclass")
    return cls


def ref_of(cls: type[Controller], spec: str | None = None) -> LawRef:
    """The :class:`LawRef` of a law class; ``spec`` defaults to the shipped name, the file
    (``/…/file.py:Class``) a file law was loaded from, or ``module:Class``. A class defined in
    a script (``__main__``) has no spec another process can import."""
    check_contract(cls, spec or cls.__name__)
    source = _module_file(cls)
    module = sys.modules.get(cls.__module__)
    loaded_sha = getattr(module, _SOURCE_SHA, None)
    if spec is None:
        if SHIPPED_LAWS.get(cls.law, ("",))[0] == f"{cls.__module__}:{cls.__qualname__}":
            spec = cls.law
        elif cls.__module__.startswith(_FILE_PREFIX) and source is not None:
            spec = f"{source}:{cls.__qualname__}"
        else:
            spec = f"{cls.__module__}:{cls.__qualname__}"
    return LawRef(spec, cls, source, loaded_sha or _sha256(source))


def _module_file(cls: type) -> str | None:
    try:
        return inspect.getsourcefile(cls)
    except (TypeError, OSError):
        return None


#: Modules loaded from a file by spec are named with this prefix, and carry the SHA-256 of the
#: source they were executed from in this attribute.
_FILE_PREFIX = "ddarm_user_law_"
_SOURCE_SHA = "__ddarm_source_sha256__"


@lru_cache(maxsize=1)
def _entry_points() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available_laws() -> dict[str, str]:
    """Every law that has a name, with where it comes from: ``packaged`` (shipped with ddarm)
    or ``entry point package.module:Class``."""
    out = {name: "packaged" for name in SHIPPED}
    for name, ep in _entry_points().items():
        out.setdefault(name, f"entry point {ep.value}")
    return out


def resolve_law(spec: str, base_dir: Path | None = None) -> LawRef:
    """The law that ``spec`` names (see the module docstring)."""
    spec = spec.strip()
    if spec in SHIPPED:
        return ref_of(SHIPPED[spec], spec)
    eps = _entry_points()
    if spec in eps:
        try:
            cls = eps[spec].load()
        except Exception as exc:
            raise LawError(f"law {spec!r} (entry point {eps[spec].value}): {exc}") from exc
        return ref_of(check_contract(cls, spec), spec)
    if ":" not in spec:
        if spec.endswith(".py"):
            raise LawError(f"law {spec!r}: a law file needs its class too, e.g. {spec}:MyLaw")
        raise UnknownNameError(
            "law", spec, available_laws(), "or package.module:Class or path/to/file.py:Class"
        )
    where, _, name = spec.rpartition(":")
    if where.endswith(".py"):
        path = Path(where).expanduser()
        if not path.is_absolute():
            path = (base_dir or Path.cwd()) / path
        path = path.resolve()
        module = _load_file(path, spec)
        canonical = f"{path}:{name}"
    else:
        try:
            module = importlib.import_module(where)
        except Exception as exc:
            raise LawError(f"law {spec!r}: cannot import {where!r}: {exc}") from exc
        canonical = spec
    cls = getattr(module, name, None)
    if cls is None:
        raise LawError(f"law {spec!r}: {where} has no attribute {name!r}")
    return ref_of(check_contract(cls, spec), canonical)


def _load_file(path: Path, spec: str) -> Any:
    """Import the Python file ``path`` once per process, under a name of its own."""
    if not path.is_file():
        raise LawError(f"law {spec!r}: no such file {path}")
    digest = hashlib.sha256(str(path).encode()).hexdigest()[:12]
    mod_name = f"{_FILE_PREFIX}{path.stem}_{digest}"
    source_sha = _sha256(str(path))
    cached = sys.modules.get(mod_name)
    if cached is not None and getattr(cached, _SOURCE_SHA, None) == source_sha:
        return cached  # the file is as it was imported; else import it again, as it is now
    loader_spec = importlib.util.spec_from_file_location(mod_name, path)
    if loader_spec is None or loader_spec.loader is None:
        raise LawError(f"law {spec!r}: cannot load {path} as Python")
    module = importlib.util.module_from_spec(loader_spec)
    setattr(module, _SOURCE_SHA, source_sha)  # the hash of the code that runs
    sys.modules[mod_name] = module  # before exec: dataclasses and pickling look it up
    try:
        loader_spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[mod_name]
        raise LawError(
            f"law {spec!r}: {path} failed to import: {type(exc).__name__}: {exc}"
        ) from exc
    return module


def make_controller(
    law: type[Controller], gains: Any, period_s: float, arm: ArmModel | None
) -> Controller:
    """Build ``law`` the one way every law is built: with its gains, the loop period and the
    controller's model of the arm (passed only to laws that declare ``needs_arm``)."""
    return law(gains, period_s, arm if law.needs_arm else None)
