"""What ran, for a run's provenance: the versions of ddarm and of the libraries that computed
it, the git commit of a source checkout, the platform."""

from __future__ import annotations

import platform
import subprocess
from functools import lru_cache
from pathlib import Path

import mujoco
import numpy as np

import ddarm


@lru_cache(maxsize=1)
def git_commit() -> str | None:
    """ddarm's commit when it runs from a git checkout of itself (not from a wheel installed
    in a virtualenv that may sit inside someone else's repository)."""
    root = Path(__file__).resolve().parents[2]
    if not ((root / "src" / "ddarm").is_dir() and (root / ".git").exists()):
        return None
    try:
        r = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        return r.stdout.strip() or None if r.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


def versions() -> dict[str, str]:
    import pinocchio  # lazy: defers pinocchio

    return {
        "ddarm": ddarm.__version__,
        "mujoco": mujoco.__version__,
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }
