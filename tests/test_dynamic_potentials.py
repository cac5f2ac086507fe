"""Dynamic potentials (§7.5.2): with the goal close behind an obstacle, its avoidance potential
shifts the field's minimum off the goal (Fig. 7.12a); reshaping it once the arm is downhill
puts the minimum back on the goal (Fig. 7.12b)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from ddarm.potentials import Avoidance, ConicalWell, Obstacle, Rectangle
from ddarm.potentials.dynamic import DynamicObstacle, field_now


def _minimum(field, x0):  # type: ignore[no-untyped-def]
    def fun(x: np.ndarray):  # type: ignore[no-untyped-def]
        U, G = field.potential_gradient(x[None, :])
        return float(U[0]), G[0]

    return minimize(fun, x0, jac=True, method="BFGS").x


def test_reshaping_downhill_restores_the_goal_as_minimum():
    """Static: the minimum sits more than 2 cm past the goal; after the switch, within 1 mm.

    The goal lies inside the smallest circle round the rectangle, where, as §7.5.2 says,
    increasing α does not help (α = 40 alone leaves the minimum 30 cm off); the downhill
    shape lowers β_n, which makes the potential hug the rectangle ("nonspherical")."""
    rect = Rectangle(centre=(0.0, 0.0), width=0.5, height=1.0)
    goal = (0.45, 0.0)
    well = ConicalWell(goal, k=1.0, s=0.5)
    steeper = Obstacle(rect, Avoidance(A=0.2), alpha=40.0)
    assert np.linalg.norm(_minimum(field_now([], (well,)), np.array([0.6, 0.05])) - goal) < 1e-6
    off = _minimum(
        field_now([DynamicObstacle(steeper, steeper, goal)], (well,)), np.array([0.6, 0.05])
    )
    assert np.linalg.norm(off - goal) > 0.2
    dyn = DynamicObstacle(
        uphill=Obstacle(rect, Avoidance(A=0.2), alpha=4.0),
        downhill=Obstacle(rect, Avoidance(A=0.2), alpha=40.0, beta=0.02),
        goal=goal,
    )
    before = _minimum(field_now([dyn], (well,)), np.array([0.6, 0.05]))
    assert np.linalg.norm(before - goal) > 0.02
    assert not dyn.update(np.array([-1.0, 0.2]))  # still uphill
    assert dyn.update(np.array([0.3, 0.4]))  # past the obstacle's centre plane
    after = _minimum(field_now([dyn], (well,)), np.array([0.6, 0.05]))
    assert np.linalg.norm(after - goal) < 1e-3
