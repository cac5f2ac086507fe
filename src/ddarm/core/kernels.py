"""What numba's cache holds of ddarm's compiled kernels: a run whose kernels are not cached
compiles them first (once: numba keeps them beside their modules, in ``__pycache__``, or in
``NUMBA_CACHE_DIR``), and the command line says so when it happens (``ddarm run``,
:func:`compile_notice`: numba's compile event, which fires only on a cache miss)."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: What compiling one kernel costs, on a machine of two cores [s] (``benchmarks/
#: bench_startup.py``: a press's cold run over its warm one, 2.2 s, for its six kernels).
COMPILE_S_PER_KERNEL = 0.4
#: What the potentials' kernels cost, compiled when a run first evaluates a field
#: (``potential_field_force`` and the root solver it inlines: 11-12 s of numba's compile alone
#: on a quiet two-core machine, 19-22 s of a run's wall time on a loaded one) [s].
POTENTIALS_COMPILE_S = 20.0
#: The potentials' kernels: compiled only by a run whose law evaluates a field.
POTENTIALS = "ddarm.potentials."


@dataclass(frozen=True)
class KernelCache:
    """The kernels of the loaded modules (those compiled on their own: an inlined one is
    compiled inside its callers): how many there are, how many numba's cache lacks (of them,
    the potentials'), and the folder where it keeps them."""

    kernels: int
    uncached: int
    folder: Path | None
    uncached_potentials: int = 0


def cached(kernel: object) -> bool | None:
    """Whether numba's cache holds ``kernel`` (a dispatcher with ``cache=True``) compiled for
    its present source: numba's own check, that the index exists and was written for this
    source; None where that cannot be told (no cache, or another numba's layout)."""
    cache = getattr(kernel, "_cache", None)
    if getattr(getattr(cache, "_cache_file", None), "_index_path", None) is None:
        return None
    try:
        return bool(cache._cache_file._load_index())  # type: ignore[union-attr]
    except Exception:  # another numba's layout
        return None


def kernel_cache() -> KernelCache:
    """The state of numba's cache for the compiled kernels of the ddarm modules imported so
    far (import the run's modules first: a kernel is found on its module)."""
    seen: set[int] = set()
    kernels = uncached = potentials = 0
    folders: list[str] = []
    for name, module in list(sys.modules.items()):
        if not name.startswith("ddarm.") or module is None:
            continue
        for value in list(vars(module).values()):
            cache = getattr(value, "_cache", None)
            index = getattr(getattr(cache, "_cache_file", None), "_index_path", None)
            if index is None or id(value) in seen or not hasattr(value, "py_func"):
                continue
            if getattr(value, "targetoptions", {}).get("inline") == "always":
                continue  # compiled inside the kernels that call it, not on its own
            seen.add(id(value))
            kernels += 1
            held = cached(value)
            if held is None:  # another numba's layout: say nothing rather than always
                continue
            if not held:
                uncached += 1
                potentials += value.py_func.__module__.startswith(POTENTIALS)
                folders.append(str(Path(index).parent))
    # NUMBA_CACHE_DIR's folder, or beside ddarm's modules (each package's __pycache__)
    try:
        folder = Path(os.path.commonpath(folders)) if folders else None
    except ValueError:  # on several drives
        folder = None
    return KernelCache(kernels, uncached, folder, potentials)


@dataclass
class CompileWatch:
    """What a :func:`compile_notice` saw: the seconds spent compiling ddarm's kernels (the
    outermost compilations, each counted once) and the lines it said."""

    seconds: float = 0.0
    said: list[str] = field(default_factory=list)


def notice(kernel_module: str, cache: KernelCache) -> str:
    """The line said when a kernel of ``kernel_module`` is first compiled: the potentials'
    (one group, :data:`POTENTIALS_COMPILE_S`) or the others (:data:`COMPILE_S_PER_KERNEL`
    each, for those the loaded modules have uncached)."""
    where = ""
    if cache.folder is not None:
        inside = os.environ.get("NUMBA_CACHE_DIR") is None and cache.folder.name != "__pycache__"
        where = f", cached in {cache.folder}" + ("/*/__pycache__" if inside else "")
    if kernel_module.startswith(POTENTIALS):
        return (
            f"compiling the potentials' kernels once: about {POTENTIALS_COMPILE_S:.0f} s{where}; "
            "later runs start at once"
        )
    plain = max(1, cache.uncached - cache.uncached_potentials)
    return (
        f"compiling ddarm's kernels once: about {max(1, round(plain * COMPILE_S_PER_KERNEL))} s"
        f"{where}; later runs start at once"
    )


@contextmanager
def compile_notice(say: Callable[[str], None]) -> Iterator[CompileWatch]:
    """Within the block, say (once for the potentials' kernels, once for the others) when
    numba starts compiling one of ddarm's kernels because the cache lacks it, and time what
    the compilations take. Nothing is said when every kernel the block calls is cached."""
    # lazy: numba's event API; the modules that call this have loaded numba already
    from numba.core import event

    watch = CompileWatch()

    class Listener(event.Listener):
        def __init__(self) -> None:
            self.depth = 0  # compilations nest (a kernel's callees): the outermost is timed
            self.started = 0.0
            self.groups: set[bool] = set()  # said for: the potentials' (True), the others

        def on_start(self, ev: Any) -> None:
            if self.depth == 0:
                self.started = time.perf_counter()
            self.depth += 1
            module = getattr(getattr(ev.data.get("dispatcher"), "py_func", None), "__module__", "")
            group = module.startswith(POTENTIALS)
            if module.startswith("ddarm.") and group not in self.groups:
                self.groups.add(group)
                watch.said.append(notice(module, kernel_cache()))
                say(watch.said[-1])

        def on_end(self, ev: Any) -> None:
            self.depth -= 1
            if self.depth == 0:
                watch.seconds += time.perf_counter() - self.started

    with event.install_listener("numba:compile", Listener()):
        yield watch
