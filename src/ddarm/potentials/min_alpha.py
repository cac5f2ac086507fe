"""The smallest α that keeps a rectangle across the path free of a local minimum (§7.5.1).

The worst case of eqs. 7.33-7.52: a rectangle centred at the origin, its long side along x,
the well's centre at (0, y0) below it (y0 < −h/2). On the uphill axis x = 0 the obstacle's
push and the well's pull balance at some y* (eqs. 7.39-7.42 for a quadratic well, 7.50-7.52
for a conical one), and because a superquadric contour is flat where it crosses an axis
(n > 1) that point is always a local minimum mathematically. Its basin is a depression whose
first maximum along x lies at x* (eq. 7.46); α shrinks it, and the thesis' criterion is that
the depression, 2 x*, be narrower than the resolution δ of the system.

The thesis solves eqs. 7.40-7.46 with n and the semi-axes held fixed while differentiating.
Here the same two steps are taken on the exact field of ``ddarm.potentials`` (n = n(K) and
its derivative included): y* is the root of ∂U/∂y along the axis and x* the first root of
∂U/∂x at y*, both by bracketing root finders; α_min is then the root of 2 x*(α) = δ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ddarm.potentials.energies import Avoidance, ConicalWell, QuadraticWell
from ddarm.potentials.field import Field, Obstacle
from ddarm.potentials.shapes import Rectangle


@dataclass(frozen=True)
class AcrossThePath:
    """The worst-case configuration: a ``length`` × ``thickness`` rectangle centred at the
    origin across the path, the well's centre ``distance`` below its centre. ``well`` is
    ``quadratic`` (U = ℓ |x|², eq. 7.34) or ``conical`` (U = 2ℓs|x| − ℓs², eq. 7.47)."""

    length: float
    thickness: float
    distance: float
    well: str = "conical"
    ell: float = 1.0
    s: float = 0.5
    A: float = 1.0

    def __post_init__(self) -> None:
        if self.well not in ("quadratic", "conical"):
            raise ValueError(f"well must be quadratic or conical, got {self.well!r}")
        if self.length < self.thickness:
            raise ValueError("length is the long side: length >= thickness")
        if self.distance <= self.thickness / 2:
            raise ValueError("the well's centre must lie outside the rectangle")

    def field(self, alpha: float, angle_rad: float = 0.0) -> Field:
        """The field, the rectangle turned by ``angle_rad`` about its centre."""
        rect = Rectangle(
            centre=(0.0, 0.0), width=self.length, height=self.thickness, orientation=angle_rad
        )
        goal = (0.0, -self.distance)
        w: QuadraticWell | ConicalWell
        if self.well == "quadratic":
            w = QuadraticWell(goal, k=2.0 * self.ell)
        else:
            w = ConicalWell(goal, k=self.ell, s=self.s)
        return Field((Obstacle(rect, Avoidance(self.A), alpha=alpha),), (w,))


@dataclass(frozen=True)
class Depression:
    """The uphill equilibrium (0, y*) and the first maximum x* of U(x, y*) beside it."""

    y_star: float
    x_star: float

    @property
    def width(self) -> float:
        return 2.0 * self.x_star


def _grad(field: Field, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return field.potential_gradient(np.column_stack([x, y]))[1]


def depression(config: AcrossThePath, alpha: float) -> Depression:
    """y* (root of ∂U/∂y on the axis) and x* (first root of ∂U/∂x at y*, after it was
    positive); x* is ∞ when U rises along x as far as the rectangle's length and beyond."""
    field = config.field(alpha)
    top = config.thickness / 2

    def dUdy(y: float) -> float:
        return float(_grad(field, np.zeros(1), np.array([y]))[0, 1])

    # ∂U/∂y → −∞ at the surface, > 0 far away; grow the outer end until it is positive
    lo, hi = top + 1e-4 * config.thickness, top + config.length
    while dUdy(hi) <= 0:
        hi = top + 2.0 * (hi - top)
    # the obstacle's push can be too weak to hold the mass off the surface at all
    y_star = lo if dUdy(lo) >= 0 else float(brentq(dUdy, lo, hi, xtol=1e-14, rtol=1e-14))

    xs = config.length * np.geomspace(1e-9, 3.0, 2000)
    gx = _grad(field, xs, np.full_like(xs, y_star))[:, 0]
    falling = np.flatnonzero(gx <= 0)
    if not len(falling):
        return Depression(y_star, np.inf)
    i = int(falling[0])
    if i == 0:
        return Depression(y_star, 0.0)

    def dUdx(x: float) -> float:
        return float(_grad(field, np.array([x]), np.array([y_star]))[0, 0])

    x_star = float(brentq(dUdx, xs[i - 1], xs[i], xtol=1e-15, rtol=1e-12))
    return Depression(y_star, x_star)


def minimum_alpha(
    config: AcrossThePath,
    resolution: float,
    bracket: tuple[float, float] = (0.5, 100.0),
) -> float:
    """The smallest α whose uphill depression is narrower than ``resolution`` (2 x* = δ,
    §7.5.1), by Brent's method on log α over ``bracket``."""
    if resolution <= 0:
        raise ValueError("resolution must be positive")

    def excess(log_alpha: float) -> float:
        w = depression(config, float(np.exp(log_alpha))).width
        return float(np.log(np.clip(w, 1e-300, 1e6) / resolution))

    lo, hi = np.log(bracket[0]), np.log(bracket[1])
    if excess(lo) <= 0:
        return float(bracket[0])
    if excess(hi) > 0:
        raise ValueError(f"no α in {bracket} makes the depression narrower than {resolution}")
    return float(np.exp(brentq(excess, lo, hi, xtol=1e-6)))


def grid_minima(field: Field, lower: np.ndarray, upper: np.ndarray, spacing: float) -> np.ndarray:
    """Local minima as a system of resolution ``spacing`` sees them: the points of a grid
    (one vectorized evaluation) whose potential is below all eight neighbours'. (M, 2)."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    nx, ny = (np.floor((upper - lower) / spacing).astype(int) + 1).tolist()
    xs = lower[0] + spacing * np.arange(nx)
    ys = lower[1] + spacing * np.arange(ny)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    U = field.potential(np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
    core = U[1:-1, 1:-1]
    is_min = np.ones_like(core, dtype=bool)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di or dj:
                is_min &= core < U[1 + di : nx - 1 + di, 1 + dj : ny - 1 + dj]
    i, j = np.nonzero(is_min)
    return np.column_stack([xs[i + 1], ys[j + 1]])
