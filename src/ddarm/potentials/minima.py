"""Local minima of a field and the motion of a unit point mass in it (thesis §7.5, §7.6.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from ddarm.potentials.field import Field


def local_minima(
    field: Field, lower: np.ndarray, upper: np.ndarray, n_per_axis: int = 12, tol: float = 1e-3
) -> np.ndarray:
    """Distinct local minima (M, d) of ``field`` inside the box [lower, upper], found by
    L-BFGS-B (analytic gradient) from a grid of starts; minima closer than ``tol`` merge."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    axes = [np.linspace(lo, hi, n_per_axis) for lo, hi in zip(lower, upper, strict=True)]
    starts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(lower))
    found: list[np.ndarray] = []

    def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
        U, G = field.potential_gradient(x[None, :])
        return float(U[0]), G[0]

    for x0 in starts:
        res = minimize(
            fun, x0, jac=True, method="L-BFGS-B", bounds=list(zip(lower, upper, strict=True))
        )
        x = res.x
        on_edge = np.any(np.isclose(x, lower, atol=1e-6) | np.isclose(x, upper, atol=1e-6))
        if res.success and not on_edge and not any(np.linalg.norm(x - f) < tol for f in found):
            found.append(x)
    return np.array(found).reshape(-1, len(lower))


@dataclass(frozen=True)
class PointMassRun:
    t_s: np.ndarray
    x: np.ndarray  # (n, d)
    reached: bool
    final_distance: float


def simulate_point_mass(
    field: Field,
    x0: np.ndarray,
    goal: np.ndarray,
    damping: float = 1.0,
    t_end: float = 60.0,
    tol: float = 0.02,
) -> PointMassRun:
    """A unit point mass, ẍ = −∇U(x) − D ẋ, from rest at ``x0`` (§7.6.1's second method)."""
    x0 = np.asarray(x0, float)
    d = len(x0)

    def rhs(_t: float, y: np.ndarray) -> np.ndarray:
        x, v = y[:d], y[d:]
        return np.concatenate([v, field.force(x[None, :])[0] - damping * v])

    sol = solve_ivp(
        rhs, (0.0, t_end), np.concatenate([x0, np.zeros(d)]), rtol=1e-7, atol=1e-9, max_step=0.1
    )
    x = sol.y[:d].T
    dist = float(np.linalg.norm(x[-1] - np.asarray(goal)))
    return PointMassRun(sol.t, x, dist < tol, dist)
