"""A potential field: the sum of obstacle energies and attractive wells, with U and −∇U
evaluated on (N, d) points in one call."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ddarm.potentials import compiled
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
    #: the shape as the compiled evaluator takes it
    _params: compiled.ShapeParameters = field(init=False, repr=False, compare=False)
    _point_args: tuple[Any, ...] = field(init=False, repr=False, compare=False)  # gradient_at's

    def __post_init__(self) -> None:
        params = compiled.parameters(self.shape)
        object.__setattr__(self, "_params", params)
        e = self.energy
        kinds = {Avoidance: compiled.ENERGY_AVOIDANCE, Approach: compiled.ENERGY_APPROACH}
        energy = (kinds.get(type(e), compiled.ENERGY_FIRAS), e.A, getattr(e, "r0", 0.0))
        object.__setattr__(self, "_point_args", (*params, self.alpha, self.beta, *energy))

    def gradient_at(self, point: np.ndarray, K_warm: np.ndarray) -> np.ndarray:
        """∇U (d,) at one point (d,), warm-started from and updating ``K_warm`` (1,) (the
        tick before's K; negative: none): the loop's path, one compiled call where the metric
        is the superquadric one. The same numbers as :meth:`evaluate`."""
        if self.metric == "superquadric":
            grad = np.empty(len(point))
            compiled.obstacle_gradient_point(point, *self._point_args, K_warm, grad)  # type: ignore[call-arg]
            return grad
        K, _, G = self.evaluate(np.asarray(point, dtype=float)[None, :])
        K_warm[:] = K
        return G[0]

    def distance_gradient(
        self, points: np.ndarray, K_warm: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The distance K (N,) of (N, d) points in the obstacle's metric and its gradient
        (N, d): the superquadric pseudo-distance (eqs. 7.12-7.15), by the compiled evaluator
        (warm-started from ``K_warm``, the tick before's K, where given), or the true,
        flat-sided one."""
        if self.metric == "euclidean":
            return self.shape.euclidean_distance_gradient(points)
        return compiled.pseudo_distance_gradient(
            self._params, points, self.alpha, self.beta, K_warm
        )

    def distance(self, points: np.ndarray) -> np.ndarray:
        """The distance K (N,) of (N, d) points in the obstacle's metric."""
        return self.distance_gradient(points)[0]

    def evaluate(
        self, points: np.ndarray, K_warm: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The distance K (N,), the potential U (N,) and its gradient ∇U (N, d): in one
        compiled pass (threaded for large batches) in the superquadric metric."""
        if self.metric == "superquadric":
            return compiled.obstacle_evaluate(self._point_args, points, K_warm)
        K, dK = self.distance_gradient(points, K_warm)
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

    def potential_gradient(
        self, points: np.ndarray, warm: list[np.ndarray] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """U (N,) and ∇U (N, d) at (N, d) points. ``warm``, one K array (N,) per obstacle
        (negative: none), warm-starts each obstacle's K and is overwritten with the new K:
        the loop passes the same list every tick."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        U: np.ndarray | None = None
        G = np.zeros_like(pts)
        for i, ob in enumerate(self.obstacles):
            K, u, g = ob.evaluate(pts, None if warm is None else warm[i])
            if warm is not None:
                warm[i][:] = K
            if U is None:  # the first term's arrays are the sums' (no pass over zeros)
                U, G = u, g
            else:
                U += u
                G += g
        for well in self.wells:
            u, g = well.potential_gradient(pts)
            if U is None:
                U, G = u, g
            else:
                U += u
                G += g
        return (np.zeros(len(pts)) if U is None else U), G

    def potential(self, points: np.ndarray) -> np.ndarray:
        """U at (N, d) points."""
        return self.potential_gradient(points)[0]

    def force(self, points: np.ndarray) -> np.ndarray:
        """−∇U at (N, d) points."""
        return -self.potential_gradient(points)[1]
