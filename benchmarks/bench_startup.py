"""The first contact's cost (``make bench``, issue 26): the process time of ``ddarm --version``
and of ``ddarm run press_soft`` (1 s simulated, no plots) with numba's cache cold (an empty
``NUMBA_CACHE_DIR``: every kernel the run uses is compiled) and warm (the same cache, again).
Target: cold at most 2x warm. Best of ``REPEATS`` each, in fresh processes."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPEATS = 3
RUN = ["run", "press_soft", "--set", "duration_s=1.0", "--no-plots", "--json"]


def _time(args: list[str], cwd: Path, cache: Path) -> float:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ddarm", *args], cwd=cwd, env=env, check=True,
                   capture_output=True)  # fmt: skip
    return time.perf_counter() - t0


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        version = min(_time(["--version"], root, root / "v") for _ in range(REPEATS))
        cold, warm = [], []
        for i in range(REPEATS):
            cache = root / f"cache{i}"
            cold.append(_time([*RUN, "--out", f"cold{i}"], root, cache))
            warm.append(_time([*RUN, "--out", f"warm{i}"], root, cache))
        c, w = min(cold), min(warm)
        print(f"ddarm --version: {version:.2f} s")
        print(f"ddarm run press_soft (1 s): cold {c:.2f} s, warm {w:.2f} s, "
              f"cold/warm {c / w:.2f} (target <= 2)")  # fmt: skip


if __name__ == "__main__":
    main()
