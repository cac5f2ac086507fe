"""A potential field: the sum of obstacle energies and attractive wells, with U and −∇U
evaluated on (N, d) points in one call."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ddarm.potentials.energies import Approach, Avoidance, ConicalWell, Firas, QuadraticWell
from ddarm.potentials.shapes import Shape

Energy = Avoidance | Approach | Firas
Well = QuadraticWell | ConicalWell


@dataclass(frozen=True)
class Obstacle:
    """One shape with its energy and the α, β of eqs. 7.15 and 7.31."""

    shape: Shape
    energy: Energy
    alpha: float = 7.0
    beta: float = 1.0
    metric: str = "superquadric"  # or "euclidean": the flat-sided distance (FIRAS's own)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """The distance K (N,) of (N, d) points in the obstacle's metric: the superquadric
        pseudo-distance (eqs. 7.12-7.15) or the true, flat-sided one."""
        if self.metric == "euclidean":
            return self.shape.euclidean_distance_gradient(points)[0]
        return self.shape.pseudo_distance(points, self.alpha, self.beta)

    def evaluate(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The distance K (N,), the potential U (N,) and its gradient ∇U (N, d)."""
        if self.metric == "euclidean":
            K, dK = self.shape.euclidean_distance_gradient(points)
        else:
            K, dK = self.shape.pseudo_distance_gradient(points, self.alpha, self.beta)
        U, dU = self.energy(K, self.alpha)
        return K, U, dU[:, None] * dK

    def potential_gradient(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        _, U, G = self.evaluate(points)
        return U, G


@dataclass(frozen=True)
class Field:
    """U(x) = Σ obstacles + Σ wells; ``force`` is −∇U (analytic)."""

    obstacles: tuple[Obstacle, ...] = ()
    wells: tuple[Well, ...] = field(default_factory=tuple)

    def potential_gradient(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        U = np.zeros(len(pts))
        G = np.zeros_like(pts)
        for term in (*self.obstacles, *self.wells):
            u, g = term.potential_gradient(pts)
            U += u
            G += g
        return U, G

    def potential(self, points: np.ndarray) -> np.ndarray:
        """U at (N, d) points."""
        return self.potential_gradient(points)[0]

    def force(self, points: np.ndarray) -> np.ndarray:
        """−∇U at (N, d) points."""
        return -self.potential_gradient(points)[1]
