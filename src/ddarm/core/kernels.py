"""What numba's cache holds of ddarm's compiled kernels: a run whose kernels are not cached
compiles them first (once: numba keeps them beside their modules, in ``__pycache__``, or in
``NUMBA_CACHE_DIR``), and the command line says so before it starts (``ddarm run``)."""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

#: What compiling one kernel costs, on a machine of two cores [s] (``benchmarks/
#: bench_startup.py``: a press's cold run over its warm one, 2.2 s, for its six kernels).
COMPILE_S_PER_KERNEL = 0.4
#: What the potentials' kernels cost on top, compiled when a run first evaluates a field
#: (``potential_field_force`` and the root solver it inlines: 11-12 s on two cores) [s].
POTENTIALS_COMPILE_S = 12.0
#: The potentials' kernels: compiled only by a run whose law evaluates a field.
POTENTIALS = "ddarm.potentials."
#: The modules whose kernels every run calls (the plant's actuation, the sensors, the PD of
#: the axes under position control): the cache is cold while one of them is not cached. The
#: others (a law's, the potentials') compile when a run first needs them.
EVERY_RUN = ("ddarm.plant.", "ddarm.sensing.", "ddarm.control.position", "ddarm.control.hybrid")


@dataclass(frozen=True)
class KernelCache:
    """The kernels of the loaded modules: how many there are, how many numba's cache lacks,
    and the folder where it keeps them."""

    kernels: int
    uncached: int
    folder: Path | None
    uncached_every_run: int = 0
    uncached_potentials: int = 0

    @property
    def cold(self) -> bool:
        """A kernel every run calls is not cached."""
        return self.uncached_every_run > 0

    def message(self) -> str:
        """The line that says what the first run costs."""
        where = ""
        if self.folder is not None:
            inside = os.environ.get("NUMBA_CACHE_DIR") is None and self.folder.name != "__pycache__"
            where = f", cached in {self.folder}" + ("/*/__pycache__" if inside else "")
        plain = self.uncached - self.uncached_potentials
        about = max(1, round(plain * COMPILE_S_PER_KERNEL))
        more = (
            f" (and about {POTENTIALS_COMPILE_S:.0f} s more for the potentials' when a run first "
            "evaluates a field)"
            if self.uncached_potentials
            else ""
        )
        return (
            f"compiling ddarm's kernels once ({self.uncached} of {self.kernels}): about {about} s"
            f"{more}{where}; later runs start at once"
        )


def kernel_cache() -> KernelCache:
    """The state of numba's cache for the compiled kernels of the ddarm modules imported so
    far (import the run's modules first: a kernel is found on its module)."""
    seen: set[int] = set()
    kernels = uncached = every_run = potentials = 0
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
            try:  # numba's own check: the index exists and was written for this source
                cached = bool(cache._cache_file._load_index())  # type: ignore[union-attr]
            except Exception:  # another numba's layout: say nothing rather than always
                continue
            if not cached:
                uncached += 1
                every_run += value.py_func.__module__.startswith(EVERY_RUN)
                potentials += value.py_func.__module__.startswith(POTENTIALS)
                folders.append(str(Path(index).parent))
    # NUMBA_CACHE_DIR's folder, or beside ddarm's modules (each package's __pycache__)
    try:
        folder = Path(os.path.commonpath(folders)) if folders else None
    except ValueError:  # on several drives
        folder = None
    return KernelCache(kernels, uncached, folder, every_run, potentials)
