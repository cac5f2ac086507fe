"""Superquadric potentials: the cost of the force on the end effector, how it grows with the
number of objects, and a batched 1000 × 1000 grid (``make bench``).

Reported as rates against the thesis' 1990 arm (375 Hz for one object, 200 Hz for two) and
as ratios against a baseline timed in the same run: one quadratic well's force (no root
finding). Each figure is the best of ``REPEATS``.

Then the compiled evaluator of K and ∇K (``ddarm.potentials.compiled``), which the fields do
not use yet (issue 12): one point cold and warm-started, eight obstacles, and a grid's cost
per point against a vectorized quadratic well's.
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
    compiled(base, p, grid)


def compiled(base: float, p: np.ndarray, grid: np.ndarray) -> None:
    """The compiled K and ∇K (the kernel alone: the energy and the sum are not in it)."""
    from ddarm.potentials.compiled import parameters, pseudo_distance_gradient_kernel

    def kernel(prm, pts, warm, K, G):  # type: ignore[no-untyped-def]
        return pseudo_distance_gradient_kernel(pts, *prm, 7.0, 1.0, warm, K, G)

    shapes = [field(8).obstacles[i].shape for i in range(8)]
    prms = [parameters(s) for s in shapes]
    K, G = np.empty(1), np.empty((1, 2))
    cold = np.full(1, -1.0)
    kernel(prms[0], p, cold, K, G)  # compile
    one_cold = best(lambda: kernel(prms[0], p, cold, K, G), 2000)
    warm = K.copy()
    one_warm = best(lambda: kernel(prms[0], p, warm, K, G), 2000)
    eight = best(lambda: [kernel(q, p, cold, K, G) for q in prms], 500)
    print("compiled K and ∇K (ddarm.potentials.compiled; the fields do not use it yet):")
    print(
        f"  one object, one point: {one_cold * 1e6:.2f} µs cold ({one_cold / base:.2f}x the well),"
        f" {one_warm * 1e6:.2f} µs warm-started ({one_warm / base:.2f}x)"
    )
    print(f"  eight objects, one point: {eight * 1e6:.1f} µs ({eight / base:.1f}x the well)")
    n = len(grid)
    Kg, Gg = np.empty(n), np.empty((n, 2))
    t0 = time.perf_counter()
    kernel(prms[0], grid, np.full(n, -1.0), Kg, Gg)
    t_grid = (time.perf_counter() - t0) / n
    well = Field((), (QuadraticWell((0.0, 8.0), k=1.0),))
    t0 = time.perf_counter()
    well.force(grid)
    t_well = (time.perf_counter() - t0) / n
    print(
        f"  1000 x 1000 grid: {t_grid * 1e9:.0f} ns a point, {t_grid / t_well:.1f}x a vectorized"
        f" quadratic well's {t_well * 1e9:.0f} ns"
    )


if __name__ == "__main__":
    main()
