"""What a run with a camera (``[perception]``) logs beside its other columns, and its
``metrics.perception``: how close the tool came to the obstacles the camera watched, and how
far the estimate was from the truth.

The clearance of a tool point x from a box (or a rectangle, in the plane its first two
coordinates span) of half-extents h, centred at c and turned by R, is the signed Euclidean
distance to its surface, with p = Rᵀ (x − c) and e = |p| − h per axis:

    clearance = ‖max(e, 0)‖ + min(max_i e_i, 0)   [m],

positive outside, zero on the surface, minus the depth inside. It is the true distance the
potential's superquadric pseudo-distance stands in for; the other shapes, whose half-extents
vary along an axis, have no such closed form here and are left out of it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # the potentials' compiled kernels load only for a run that has obstacles
    from ddarm.potentials.shapes import Shape

#: The columns a run with a camera adds to its log.
PERCEPTION_ARRAYS = ("obstacle_centre_est_world_m", "obstacle_centre_true_world_m")


@dataclass(frozen=True)
class PerceptionRecord:
    """A run's camera as its log takes it: per tick, each watched obstacle's estimated and
    true centre (n, obstacles, 3) [m] (NaN on a planar obstacle's z), the obstacles' shapes
    (placed at their spec's centres), the frames the camera took and lost, the estimator, and
    the first tick's time at which a frame had been delivered (None: none yet; before it the
    estimate is the scenario's prior)."""

    estimated_world_m: np.ndarray
    true_world_m: np.ndarray
    shapes: tuple[Shape, ...]
    frames_taken: int
    frames_lost: int
    estimator: str
    first_frame_s: float | None

    def columns(self, k0: int, k1: int) -> dict[str, np.ndarray]:
        """Ticks ``k0`` to ``k1`` of its two columns, copies."""
        return {
            "obstacle_centre_est_world_m": self.estimated_world_m[k0:k1].copy(),
            "obstacle_centre_true_world_m": self.true_world_m[k0:k1].copy(),
        }


def has_true_distance(shape: Shape) -> bool:
    """Whether ``clearance_m`` measures ``shape``: constant half-extents (a box, a rectangle)."""
    return not any(p.slope for p in shape.profiles()) and shape.fixed_exponent is None


def clearance_m(shape: Shape, x_world_m: np.ndarray, centre_world_m: np.ndarray) -> np.ndarray:
    """The signed clearance (n,) [m] of points ``x_world_m`` (n, ≥ d) from ``shape`` placed at
    ``centre_world_m`` (n, d) at each row (the module's equation); a planar shape measures
    the first two coordinates."""
    if not has_true_distance(shape):
        raise ValueError(f"a {type(shape).__name__} has no true distance here")
    d = shape.dim
    # (x − c) Rᵀ-rotated: to_local takes (points − its centre) @ R
    local = shape.to_local(x_world_m[:, :d] - centre_world_m + np.asarray(shape.centre))
    h = np.array([p.offset for p in shape.profiles()])
    e = np.abs(local) - h
    outside = np.linalg.norm(np.maximum(e, 0.0), axis=1)
    return np.asarray(outside + np.minimum(e.max(axis=1), 0.0))


def perception_metrics(arrays: dict[str, np.ndarray], record: PerceptionRecord) -> dict[str, Any]:
    """``metrics.perception``: the minimum clearance of the true tool tip from the watched
    obstacles' true surfaces over the run, and when; the estimate's RMS and largest error
    (the distance between estimated and true centres over the ticks and obstacles, from the
    first tick whose estimate came from a frame); the frames taken and lost."""
    t = arrays["t_s"]
    n = len(t)
    x = arrays["x_tool_world_m"]
    est, true = arrays["obstacle_centre_est_world_m"], arrays["obstacle_centre_true_world_m"]
    out: dict[str, Any] = {
        "estimator": record.estimator,
        "min_clearance_m": None,
        "min_clearance_at_s": None,
        "estimate_rms_error_m": None,
        "estimate_max_error_m": None,
        "frames_taken": record.frames_taken,
        "frames_lost": record.frames_lost,
    }
    if n == 0:
        return out
    best, at = np.inf, None
    for i, shape in enumerate(record.shapes):
        if not has_true_distance(shape):
            continue
        c = clearance_m(shape, x, true[:, i, : shape.dim])
        k = int(np.argmin(c))
        if c[k] < best:
            best, at = float(c[k]), float(t[k])
    if at is not None:
        out["min_clearance_m"], out["min_clearance_at_s"] = best, at
    err = np.sqrt(np.nansum((est - true) ** 2, axis=2))  # (n, obstacles) [m]
    if record.first_frame_s is not None:
        e = err[t >= record.first_frame_s - 1e-9]
        if len(e):
            out["estimate_rms_error_m"] = float(np.sqrt(np.mean(e**2)))
            out["estimate_max_error_m"] = float(e.max())
    return out


__all__ = [
    "PERCEPTION_ARRAYS",
    "PerceptionRecord",
    "clearance_m",
    "has_true_distance",
    "perception_metrics",
]
