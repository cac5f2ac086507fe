"""Potential energies of the pseudo-distance (eqs. 7.9, 7.31, 7.32) and attractive wells
(eqs. 7.4, 7.8). Each returns U and dU/d(argument) so fields can take analytic gradients."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

_K_MIN = 1e-6  # the potential is held at its value there on and inside the surface


@dataclass(frozen=True)
class Avoidance:
    """Yukawa avoidance potential U = A e^{−αK}/K (eq. 7.31) [J]."""

    A: float = 1.0

    def __call__(self, K: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
        k = np.maximum(K, _K_MIN)
        e = np.exp(-alpha * k)
        U = self.A * e / k
        dU = -self.A * e * (alpha / k + 1.0 / k**2)  # eq. 7.38 times A
        return U, np.where(K > _K_MIN, dU, 0.0)


@dataclass(frozen=True)
class Approach:
    """Approach potential (eq. 7.32): A e^{−αK}/K for K ≥ 1, A exp(−α K^{1+1/α}) for
    0 ≤ K < 1: bounded at the surface (U = A there), so the arm can reach it gently."""

    A: float = 1.0

    def __call__(self, K: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
        k = np.maximum(K, 0.0)
        far = k >= 1.0
        kf = np.where(far, k, 1.0)
        e_far = np.exp(-alpha * kf)
        U_far = self.A * e_far / kf
        dU_far = -self.A * e_far * (alpha / kf + 1.0 / kf**2)
        p = 1.0 + 1.0 / alpha
        kn = np.where(far, 0.0, k)
        e_near = np.exp(-alpha * kn**p)
        U_near = self.A * e_near
        dU_near = -self.A * alpha * p * np.where(kn > 0, kn ** (p - 1.0), 0.0) * e_near
        return np.where(far, U_far, U_near), np.where(far, dU_far, dU_near)


@dataclass(frozen=True)
class Firas:
    """FIRAS, U = (A/2)(1/r − 1/r0)² for 0 < r < r0, 0 beyond (eq. 7.9), with r the
    pseudo-distance K (so the comparison with eq. 7.31 is on the same contours)."""

    A: float = 1.0
    r0: float = 1.5

    def __call__(self, K: np.ndarray, alpha: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        r = np.maximum(K, _K_MIN)
        near = r < self.r0
        d = 1.0 / r - 1.0 / self.r0
        U = np.where(near, 0.5 * self.A * d**2, 0.0)
        dU = np.where(near & (K > _K_MIN), -self.A * d / r**2, 0.0)
        return U, dU


@dataclass(frozen=True)
class QuadraticWell:
    """U = (k/2) |x − x_g|² (eq. 7.4), force −k (x − x_g) (eq. 7.5)."""

    goal: tuple[float, ...]
    k: float = 1.0

    def potential_gradient(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """U (N,) and ∇U (N, d) at (N, d) points."""
        return self.potential_gradient_of_offset(np.atleast_2d(points) - np.asarray(self.goal))

    def potential_gradient_of_offset(self, dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """U (N,) and ∇U (N, d) at offsets dx = x − x_g (N, d) from the goal, for a goal that
        moves (the potential-field law's reference)."""
        return 0.5 * self.k * np.sum(dx**2, axis=1), self.k * dx

    def gradient_at_offset(self, dx: np.ndarray) -> np.ndarray:
        """∇U (d,) at one offset dx (d,) from the goal: the loop's path, as
        :meth:`potential_gradient_of_offset`."""
        return self.k * dx


@dataclass(frozen=True)
class ConicalWell:
    """U = k |x|² inside radius s, 2 k s |x| − k s² outside (eq. 7.8): a bounded pull far away."""

    goal: tuple[float, ...]
    k: float = 1.0
    s: float = 0.1

    def potential_gradient(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """U (N,) and ∇U (N, d) at (N, d) points."""
        return self.potential_gradient_of_offset(np.atleast_2d(points) - np.asarray(self.goal))

    def potential_gradient_of_offset(self, dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """U (N,) and ∇U (N, d) at offsets dx = x − x_g (N, d) from the goal: ∇U = 2 k dx
        inside s, 2 k s dx/|dx| outside (the force's magnitude bounded at 2 k s)."""
        # |dx| = √(dx·dx) by the inner product (BLAS); np.linalg.norm(axis=1) sums the squares
        # in another order, 1 ulp apart at times, which a run through contact amplifies
        r = np.sqrt(np.vecdot(dx, dx))
        inner = r < self.s
        U = np.where(inner, self.k * r**2, 2 * self.k * self.s * r - self.k * self.s**2)
        safe = np.where(r > 0, r, 1.0)
        g = np.where(inner[:, None], 2 * self.k * dx, 2 * self.k * self.s * dx / safe[:, None])
        return U, g

    def gradient_at_offset(self, dx: np.ndarray) -> np.ndarray:
        """∇U (d,) at one offset dx (d,) from the goal: the loop's path, as
        :meth:`potential_gradient_of_offset` to rounding (the scale is one multiplication)."""
        r = math.sqrt(dx @ dx)
        if r < self.s:
            return (2 * self.k) * dx
        return (2 * self.k * self.s / r) * dx


ENERGIES = ("avoidance", "approach", "firas")
WELLS = ("quadratic", "conical", "none")


def make_energy(kind: str, A: float, r0: float = 1.5) -> Avoidance | Approach | Firas:
    """The obstacle energy named ``kind`` (``avoidance``, ``approach`` or ``firas``)."""
    if kind == "avoidance":
        return Avoidance(A)
    if kind == "approach":
        return Approach(A)
    if kind == "firas":
        return Firas(A, r0)
    raise ValueError(f"energy must be one of {', '.join(ENERGIES)}, got {kind!r}")


def make_well(
    kind: str, goal: tuple[float, ...], k: float, s: float
) -> QuadraticWell | ConicalWell | None:
    """The attractive well named ``kind``: ``quadratic`` (eq. 7.4, stiffness ``k``), ``conical``
    (eq. 7.8, ``k`` and radius ``s``) or ``none`` (no well: None)."""
    if kind == "quadratic":
        return QuadraticWell(goal, k=k)
    if kind == "conical":
        return ConicalWell(goal, k=k, s=s)
    if kind == "none":
        return None
    raise ValueError(f"well must be one of {', '.join(WELLS)}, got {kind!r}")
