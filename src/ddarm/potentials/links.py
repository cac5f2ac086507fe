"""Link interaction (thesis §7.6.2): the point of a link closest to an obstacle, and the joint
torques the obstacle's force there produces through that link's Jacobian (eqs. 7.54-7.56)."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
from scipy.optimize import minimize_scalar

from ddarm.potentials.field import Obstacle


def link_samples(joints: np.ndarray, n: int) -> np.ndarray:
    """(n_links · n, d) points p = a + t (b − a), t = 0 … 1 in n steps, along every link a-b
    of the chain ``joints`` (n_links + 1, d), base end first."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.concatenate([a + t * (b - a) for a, b in itertools.pairwise(joints)])


def closest_samples(K: np.ndarray, n_links: int) -> np.ndarray:
    """The index (n_links,) into :func:`link_samples`' points of each link's sample with the
    smallest distance, from those points' distances K (n_links · n,) to one obstacle."""
    per_link = np.asarray(K).reshape(n_links, -1)
    return np.arange(n_links) * per_link.shape[1] + np.argmin(per_link, axis=1)


def closest_point_on_link(
    obstacle: Obstacle, a: np.ndarray, b: np.ndarray, n: int = 65, refine: bool = True
) -> tuple[np.ndarray, float, float]:
    """The point of the link segment a-b with the smallest distance K to ``obstacle`` (in its
    metric), its K, and its fraction t along the link: a cleaner equivalent of the thesis'
    corner and side tests (§7.6.2). The link is scanned at ``n`` samples (K along a link need
    not be unimodal: it can pass near two corners), then, with ``refine``, K(a + t (b − a)) is
    minimized over t about the best sample."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    pts = link_samples(np.stack([a, b]), n)
    ks = obstacle.distance(pts)
    i = int(closest_samples(ks, 1)[0])
    ts = np.linspace(0.0, 1.0, n)
    if not refine:
        return pts[i], float(ks[i]), float(ts[i])

    def k_at(t: float) -> float:
        return float(obstacle.distance((a + t * (b - a))[None, :])[0])

    lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, n - 1)]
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
