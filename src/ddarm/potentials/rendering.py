"""Whether the control loop can render an obstacle's potential wall (the cause of the flagship's
chatter, issue 12).

A potential-field law renders the stiffness of its potential, the Hessian ∂²U/∂x², through a
sampled loop: the force is computed from the position read at the tick and held over it (a
zero-order hold), and the damping acts on a velocity differenced over n cycles (eq. 6.11),
which lags it by about n/2 ticks. Both lags turn part of a stiffness into negative damping, so
the loop can render a stiffness only up to a limit, set by the mass it moves, the damping, the
period and n (:func:`sampled_stiffness_limit`).

Where the well pulls the tool straight at an obstacle the tool comes to rest against the wall,
where the obstacle's push balances the well's pull; for a conical well that pull is 2 k s.
If the wall's stiffness there (:func:`wall_stiffness`) is above the limit, the loop is
unstable at that point: the tool's motion grows into a limit cycle, bounded by the wall's
nonlinearity and the law's force limit. In ``full_task`` with α = 10 that is a 16 Hz chatter
of 47 mm/s; α = 5 puts the wall's stiffness at the balance well below the limit.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from ddarm.potentials.field import Obstacle


def transition_matrix(
    stiffness_N_per_m: float,
    mass_kg: float,
    damping_Ns_per_m: float,
    period_s: float,
    velocity_cycles: int,
) -> np.ndarray:
    """The one-axis sampled loop's state transition, x[k+1] = A x[k]: a mass m driven by
    f_k = −k x_k − D (x_k − x_{k−n}) / (n T), held over the tick (exact ZOH discretization
    of the double integrator). The state is (x_k, v_k, x_{k−1}, …, x_{k−n})."""
    k, m, D, T, n = stiffness_N_per_m, mass_kg, damping_Ns_per_m, period_s, velocity_cycles
    size = 2 + n
    f = np.zeros(size)  # the force as a row of the state
    f[0] = -k - D / (n * T)
    f[1 + n] += D / (n * T)
    A = np.zeros((size, size))
    A[0, 0], A[0, 1] = 1.0, T
    A[0] += T * T / (2.0 * m) * f
    A[1, 1] = 1.0
    A[1] += T / m * f
    A[2, 0] = 1.0  # x_{k}, one tick older
    for i in range(3, size):
        A[i, i - 1] = 1.0
    return A


def spectral_radius(*args: float) -> float:
    """The largest |eigenvalue| of :func:`transition_matrix` (its arguments): below 1 stable."""
    return float(np.abs(np.linalg.eigvals(transition_matrix(*args))).max())  # type: ignore[arg-type]


def sampled_stiffness_limit(
    mass_kg: float, damping_Ns_per_m: float, period_s: float, velocity_cycles: int = 5
) -> float:
    """The largest stiffness [N/m] the sampled loop renders stably on ``mass_kg``: the first
    k at which :func:`spectral_radius` reaches 1, bracketed on a geometric scan from 1 N/m and
    found by Brent's method."""
    args = (mass_kg, damping_Ns_per_m, period_s, velocity_cycles)
    ks = np.geomspace(1.0, 1e9, 181)
    rho = np.array([spectral_radius(k, *args) for k in ks])
    unstable = np.flatnonzero(rho >= 1.0)
    if not len(unstable) or unstable[0] == 0:
        raise ValueError(
            f"no stable-to-unstable change of the sampled loop over k in [1, 1e9]: {args}"
        )
    i = int(unstable[0])
    return float(brentq(lambda k: spectral_radius(k, *args) - 1.0, ks[i - 1], ks[i], xtol=1e-6))


class WallStiffness(NamedTuple):
    """An obstacle potential's stiffness where its push equals a given force."""

    stiffness_N_per_m: float  #: the Hessian's largest eigenvalue there
    point: np.ndarray  #: where (d,), in the obstacle's frame of the world
    direction: np.ndarray  #: the stiffest direction (d,), a unit vector


def _directions(d: int, n: int) -> np.ndarray:
    if d == 2:
        a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        return np.column_stack([np.cos(a), np.sin(a)])
    i = np.arange(n) + 0.5  # a Fibonacci sphere: n nearly even directions
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (1.0 + 5**0.5) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def hessian(obstacle: Obstacle, point: np.ndarray, step: float) -> np.ndarray:
    """∂²U/∂x² (d, d) at ``point``: central differences of the analytic gradient, symmetrized."""
    d = len(point)
    cols = []
    for e in np.eye(d):
        plus = obstacle.evaluate((point + step * e)[None, :])[2][0]
        minus = obstacle.evaluate((point - step * e)[None, :])[2][0]
        cols.append((plus - minus) / (2.0 * step))
    H = np.column_stack(cols)
    return 0.5 * (H + H.T)


def wall_stiffness(
    obstacle: Obstacle, push_N: float, rays: int = 200, directions: np.ndarray | None = None
) -> WallStiffness:
    """The stiffness of ``obstacle``'s potential where its push |∇U| equals ``push_N``, the
    largest over rays from its centre: ``directions`` (r, d), else ``rays`` of them (a
    Fibonacci sphere in 3D, even angles in 2D).
    Along each ray the push falls from the surface outward; the point where it equals
    ``push_N`` is bracketed on 400 samples out to 50 sizes and found by Brent's method, and the
    Hessian's largest eigenvalue taken there. Rays on which the push never reaches ``push_N``
    are skipped."""
    centre = np.asarray(obstacle.shape.centre, dtype=float)
    d = len(centre)
    size = float(np.max(obstacle._params.offset))
    t = np.linspace(0.0, 50.0 * size, 401)[1:]
    best: WallStiffness | None = None
    dirs = _directions(d, rays) if directions is None else np.atleast_2d(directions)
    for u in dirs / np.linalg.norm(dirs, axis=1, keepdims=True):
        pts = centre + t[:, None] * u
        K, _, G = obstacle.evaluate(pts)
        push = np.linalg.norm(G, axis=1)
        outside = np.flatnonzero(K > 0.0)
        if not len(outside):
            continue
        j0 = int(outside[0])
        over = np.flatnonzero(push[j0:] >= push_N)
        if not len(over):
            continue
        j = j0 + int(over[-1])  # the last sample still pushing at least push_N
        if j + 1 >= len(t):
            continue

        def excess(s: float, u: np.ndarray = u) -> float:
            return (
                float(np.linalg.norm(obstacle.evaluate((centre + s * u)[None, :])[2][0])) - push_N
            )

        s = brentq(excess, t[j], t[j + 1], xtol=1e-12 * size)
        p = centre + s * u
        w, v = np.linalg.eigh(hessian(obstacle, p, 1e-6 * size))
        if best is None or w[-1] > best.stiffness_N_per_m:
            best = WallStiffness(float(w[-1]), p, v[:, -1])
    if best is None:
        raise ValueError(f"the obstacle's push never reaches {push_N} N outside it")
    return best
