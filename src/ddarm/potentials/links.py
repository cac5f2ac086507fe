"""Link interaction (thesis §7.6.2): the point of a link closest to an obstacle, and the joint
torques the obstacle's force there produces through that link's Jacobian (eqs. 7.54-7.56)."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.optimize import minimize_scalar

from ddarm.potentials.field import Obstacle


def closest_point_on_link(
    obstacle: Obstacle, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, float, float]:
    """The point of the link segment a-b with the smallest pseudo-distance K to ``obstacle``,
    its K, and its fraction t along the link: a cleaner equivalent of the thesis' corner and
    side tests, minimizing K(a + t (b − a)) over t in [0, 1]."""
    a, b = np.asarray(a, float), np.asarray(b, float)

    def k_at(t: float) -> float:
        p = (a + t * (b - a))[None, :]
        return float(obstacle.shape.pseudo_distance(p, obstacle.alpha, obstacle.beta)[0])

    # K along a link need not be unimodal (a link can pass near two corners): scan it in one
    # vectorized call, then refine the best sample's neighbourhood
    ts = np.linspace(0.0, 1.0, 65)
    ks = obstacle.shape.pseudo_distance(a + ts[:, None] * (b - a), obstacle.alpha, obstacle.beta)
    i = int(np.argmin(ks))
    lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
    res = minimize_scalar(k_at, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
    k, t = min((float(ks[i]), float(ts[i])), (float(res.fun), float(res.x)))
    return a + t * (b - a), k, t


def link_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    body: int,
    point_world: np.ndarray,
    force_world: np.ndarray,
) -> np.ndarray:
    """τ = J_pointᵀ F (nv,): the torques a force at a point of ``body`` exerts on every joint
    up to it (eqs. 7.54-7.56 for a planar arm); ``data`` must hold current kinematics."""
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, None, np.asarray(point_world, float), body)
    return jacp.T @ np.asarray(force_world, float)
