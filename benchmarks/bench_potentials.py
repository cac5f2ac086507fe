"""Superquadric potentials: the cost of the force on the end effector, how it grows with the
number of objects, and a batched 1000 × 1000 grid (``make bench``).

Reported as rates against the thesis' 1990 arm (375 Hz for one object, 200 Hz for two) and
as ratios against a baseline timed in the same run: one quadratic well's force (no root
finding). Each figure is the best of ``REPEATS``.
"""

from __future__ import annotations

import time

import numpy as np

from ddarm.potentials import Avoidance, Field, Obstacle, QuadraticWell, Rectangle

REPEATS = 5
CALLS = 200


def best(fn, calls: int = CALLS) -> float:  # type: ignore[no-untyped-def]
    """Seconds per call, best of REPEATS batches of ``calls``."""
    out = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        out.append((time.perf_counter() - t0) / calls)
    return min(out)


def field(n_objects: int) -> Field:
    obs = tuple(
        Obstacle(Rectangle(centre=(2.0 * i, 3.0), width=1.0, height=0.6), Avoidance(1.0), 7.0)
        for i in range(n_objects)
    )
    return Field(obs, (QuadraticWell((0.0, 8.0), k=1.0),))


def main() -> None:
    p = np.array([[0.3, 1.2]])
    well = Field((), (QuadraticWell((0.0, 8.0), k=1.0),))
    base = best(lambda: well.force(p))
    print(f"baseline, one quadratic well's force: {base * 1e6:.1f} µs")
    one = None
    for n in (1, 2, 4, 8):
        f = field(n)
        t = best(lambda f=f: f.force(p))
        one = one or t
        print(
            f"{n} object(s): {t * 1e6:7.0f} µs per force ({1 / t:6.0f} Hz; 1990 arm: "
            f"{'375' if n == 1 else '200' if n == 2 else '-'} Hz), {t / base:6.0f}x the well, "
            f"{t / one:4.2f}x one object"
        )
    xs = np.linspace(-4.0, 4.0, 1000)
    X, Y = np.meshgrid(xs, xs)
    grid = np.column_stack([X.ravel(), Y.ravel()])
    f1 = field(1)
    t0 = time.perf_counter()
    f1.force(grid)
    t = time.perf_counter() - t0
    print(f"1000 x 1000 grid, one object, one call: {t:.2f} s ({t / 1e6 * 1e6:.1f} µs a point)")


if __name__ == "__main__":
    main()
