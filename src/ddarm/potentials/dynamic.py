"""Dynamic potentials (thesis §7.5.2): reshape an obstacle's potential once the arm has passed
to its downhill side, so a goal close to the obstacle is the field's true minimum again."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ddarm.potentials.field import Field, Obstacle


@dataclass
class DynamicObstacle:
    """An obstacle with two parameter sets: ``uphill`` (α large enough that no local minimum
    forms in front of it, §7.5.1) while the arm is on the start side, ``downhill`` (a smaller
    potential, e.g. a larger α or A) once the arm has crossed the plane through the obstacle's
    centre normal to the goal direction. The switch is one-way per traversal: the uphill
    minimum that the downhill shape creates (Fig. 7.12b) lies in ground already covered."""

    uphill: Obstacle
    downhill: Obstacle
    goal: tuple[float, ...]
    passed: bool = field(default=False)

    def update(self, x: np.ndarray) -> bool:
        """Note where the arm is; return whether the downhill shape is now in force."""
        c = np.asarray(self.uphill.shape.centre)
        if not self.passed and float((np.asarray(x) - c) @ (np.asarray(self.goal) - c)) > 0.0:
            self.passed = True
        return self.passed

    @property
    def active(self) -> Obstacle:
        return self.downhill if self.passed else self.uphill


def field_now(obstacles: list[DynamicObstacle], wells: tuple) -> Field:
    """The field with each dynamic obstacle's current shape."""
    return Field(tuple(o.active for o in obstacles), wells)
