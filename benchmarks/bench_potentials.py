"""Superquadric potentials: the cost of the force on the end effector, how it grows with the
number of objects, and a batched 1000 × 1000 grid (``make bench``).

Reported as ratios against baselines timed in the same run: one quadratic well's force (no
root finding) for a point, a vectorized quadratic well's cost per point for the grid. Targets
(issue 12): one object at most 5x the well, eight at most 25x, a grid point at most 10x.
Beside each figure, the same force by the scipy path (``Shape.pseudo_distance_gradient``,
Chandrupatla's method through ``scipy.optimize.elementwise``), which the fields used before
the compiled evaluator and which stays its test oracle. Rates are compared with the thesis'
1990 arm (375 Hz for one object, 200 Hz for two). Each figure is the best of ``REPEATS``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ddarm.potentials import Avoidance, Field, Obstacle, QuadraticWell, Rectangle

REPEATS = 5
CALLS = 200


def best(fn, calls: int = CALLS, repeats: int = REPEATS) -> float:  # type: ignore[no-untyped-def]
    """Seconds per call, best of ``repeats`` batches of ``calls``."""
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        out.append((time.perf_counter() - t0) / calls)
    return min(out)


@dataclass(frozen=True)
class ScipyObstacle(Obstacle):
    """The same obstacle with K and ∇K by the scipy path (the fields' before issue 12)."""

    def evaluate(self, points, K_warm=None):  # type: ignore[no-untyped-def]
        K, dK = self.shape.pseudo_distance_gradient(points, self.alpha, self.beta)
        U, dU = self.energy(K, self.alpha)
        return K, U, dU[:, None] * dK


def field(n_objects: int, kind: type[Obstacle] = Obstacle) -> Field:
    obs = tuple(
        kind(Rectangle(centre=(2.0 * i, 3.0), width=1.0, height=0.6), Avoidance(1.0), 7.0)
        for i in range(n_objects)
    )
    return Field(obs, (QuadraticWell((0.0, 8.0), k=1.0),))


def main() -> None:
    p = np.array([[0.3, 1.2]])
    well = Field((), (QuadraticWell((0.0, 8.0), k=1.0),))
    field(1).force(p)  # compile
    base = best(lambda: well.force(p), 2000)
    print(f"baseline, one quadratic well's force at one point: {base * 1e6:.1f} µs")
    print("objects  compiled (x the well; target)         scipy path, before (x the well)")
    one = None
    for n, target in ((1, 5), (2, None), (4, None), (8, 25)):
        f, g = field(n), field(n, ScipyObstacle)
        t = best(lambda f=f: f.force(p), 2000)
        t_old = best(lambda g=g: g.force(p), 20)
        one = one or t
        aim = f"<= {target}x" if target else "      "
        print(
            f"{n:7d}  {t * 1e6:6.1f} µs ({t / base:5.1f}x; {aim}; {1 / t:7.0f} Hz)"
            f"   {t_old * 1e6:8.0f} µs ({t_old / base:6.0f}x; {1 / t_old:5.0f} Hz; 1990 arm: "
            f"{'375' if n == 1 else '200' if n == 2 else '-'} Hz)"
        )
    xs = np.linspace(-4.0, 4.0, 1000)
    X, Y = np.meshgrid(xs, xs)
    grid = np.column_stack([X.ravel(), Y.ravel()])
    n = len(grid)
    f1 = field(1)
    f1.force(grid[: 2 * 8192])  # compile the threaded batch kernel
    t_grid = best(lambda: f1.force(grid), 1, 3) / n
    t_well = best(lambda: well.force(grid), 1, 3) / n
    t0 = time.perf_counter()
    field(1, ScipyObstacle).force(grid)
    t_old = (time.perf_counter() - t0) / n
    print(
        f"1000 x 1000 grid, one object: {t_grid * 1e9:.0f} ns a point, {t_grid / t_well:.1f}x a "
        f"vectorized quadratic well's {t_well * 1e9:.0f} ns (target <= 10x); scipy path "
        f"{t_old * 1e6:.1f} µs a point ({t_old * n:.1f} s the grid)"
    )


if __name__ == "__main__":
    main()
