"""Moving obstacles (thesis §8.3: an obstacle's position updated in real time for the
potential): an obstacle of the field whose centre follows an
:class:`~ddarm.potentials.spec.ObstacleMotion`, placed anew at every evaluation."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ddarm.potentials import compiled
from ddarm.potentials.field import Obstacle
from ddarm.potentials.spec import ObstacleMotion


class MovingObstacle:
    """``obstacle`` (placed at its spec's centre) moved by ``motion``. The loop's path,
    :meth:`gradient_at`, writes the centre at the tick's time into the compiled evaluator's
    arguments and makes one compiled call, as a fixed obstacle's does."""

    def __init__(self, obstacle: Obstacle, motion: ObstacleMotion) -> None:
        self.obstacle = obstacle
        self.motion = motion
        self._centre0 = tuple(obstacle.shape.centre)
        self._centre = np.array(self._centre0, dtype=float)  # written each tick
        args = list(obstacle._point_args)
        args[1] = self._centre  # ShapeParameters' centre
        self._args: tuple[Any, ...] = tuple(args)

    @property
    def spec_centre(self) -> tuple[float, ...]:
        """The centre its spec gives (d,): what is known of it before it is seen."""
        return self._centre0

    def centre_at(self, t_s: float) -> np.ndarray:
        """The centre (d,) at ``t_s``."""
        return self.motion.centre_at(t_s, self._centre0)

    def at(self, t_s: float) -> Obstacle:
        """The obstacle placed where it is at ``t_s`` (an ordinary, fixed obstacle)."""
        return self.placed(self.centre_at(t_s))

    def placed(self, centre: np.ndarray) -> Obstacle:
        """The obstacle placed at ``centre`` (d,) (an ordinary, fixed obstacle)."""
        shape = dataclasses.replace(self.obstacle.shape, centre=tuple(centre))
        return dataclasses.replace(self.obstacle, shape=shape)

    def gradient_at(self, point: np.ndarray, t_s: float, K_warm: np.ndarray) -> np.ndarray:
        """∇U (d,) at one point (d,) at time ``t_s``, warm-started from ``K_warm`` (1,) and
        writing its K there (see :meth:`Obstacle.gradient_at`)."""
        return self.gradient_at_centre(point, self.centre_at(t_s), K_warm)

    def gradient_at_centre(
        self, point: np.ndarray, centre: np.ndarray, K_warm: np.ndarray
    ) -> np.ndarray:
        """∇U (d,) at one point (d,) of the obstacle placed at ``centre`` (d,): where it is,
        or where a sensor reports it (:meth:`gradient_at`'s evaluation)."""
        if self.obstacle.metric != "superquadric":
            return self.placed(centre).gradient_at(point, K_warm)
        self._centre[:] = centre
        grad = np.empty(len(point))
        compiled.obstacle_gradient_point(point, *self._args, K_warm, grad)  # type: ignore[call-arg]
        return grad
