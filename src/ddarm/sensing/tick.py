"""The sensors' arithmetic of one control tick, compiled with numba.

Each small numpy operation costs about 0.5 µs from Python, and a tick of sensing is some
twenty of them; these kernels do the same arithmetic in one call each, writing the readings
straight into row ``k`` of the run's columns. They are the loop's path; the classes in
:mod:`~ddarm.sensing.resolver`, :mod:`~ddarm.sensing.velocity` and
:mod:`~ddarm.sensing.force_sensor` hold the parameters and the plain numpy definitions, and a
test checks that both give the same bits.

No ``fastmath``: every operation rounds as numpy's does, so runs stay bitwise reproducible.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def read_joints(
    q_true: np.ndarray,
    inv_resolution: np.ndarray,
    resolution: np.ndarray,
    ring: np.ndarray,
    past: np.ndarray,
    inv_span_s: np.ndarray,
    k: int,
    q_out: np.ndarray,
    qd_out: np.ndarray,
) -> bool:
    """Resolver readings and n-cycle velocity (eq. 6.11) at tick ``k``.

    q = rint(q_true / resolution) · resolution; it is pushed into slot k mod depth of the
    ``ring`` (depth, 6) of past readings, and qd = (q − ring[past[slot]]) / (n T), with
    ``past[slot, j]`` the slot of joint j's reading n_j ticks ago and ``inv_span_s`` = 1/(n T).
    Writes ``q_out[k]`` and ``qd_out[k]``. Returns whether any reading differs from the
    previous tick's (at k = 0: from the reading the ring was reset with).
    """
    depth = ring.shape[0]
    slot = k % depth
    prev = slot - 1 if slot > 0 else depth - 1
    changed = False
    for j in range(q_true.shape[0]):
        q = np.rint(q_true[j] * inv_resolution[j]) * resolution[j]
        if q != ring[prev, j]:
            changed = True
        ring[slot, j] = q
        q_out[k, j] = q
        qd_out[k, j] = (q - ring[past[slot, j], j]) * inv_span_s[j]
    return changed


@numba.njit(cache=True)
def read_tool(
    H_tool_world: np.ndarray,
    J_tool_world: np.ndarray,
    qd: np.ndarray,
    held_tool_N: np.ndarray,
    weight_world_N: np.ndarray,
    gravity_Nm: np.ndarray,
    k: int,
    x_out: np.ndarray,
    xd_out: np.ndarray,
    f_out: np.ndarray,
    gravity_out: np.ndarray,
) -> None:
    """The tool's position, velocity J_v q̇ and the held force rotated to world, at tick ``k``.

    ``H_tool_world`` (4, 4) is the model's tool pose at the resolver readings; the force is
    R · held + the tool weight (the software weight compensation). Writes ``x_out[k]``,
    ``xd_out[k]``, ``f_out[k]``, and the model's gravity torques ``gravity_Nm`` (a view into
    Pinocchio's data, overwritten by its next call) to ``gravity_out[k]``.
    """
    for i in range(3):
        x_out[k, i] = H_tool_world[i, 3]
        s = 0.0
        for j in range(qd.shape[0]):
            s += J_tool_world[i, j] * qd[j]
        xd_out[k, i] = s
        f = H_tool_world[i, 0] * held_tool_N[0]
        f += H_tool_world[i, 1] * held_tool_N[1]
        f += H_tool_world[i, 2] * held_tool_N[2]
        f_out[k, i] = f + weight_world_N[i]
    for j in range(gravity_Nm.shape[0]):
        gravity_out[k, j] = gravity_Nm[j]


@numba.njit(cache=True)
def hold_sample(
    deflection_m: np.ndarray, neg_stiffness_N_per_m: float, noise_N: np.ndarray, held_N: np.ndarray
) -> None:
    """A force sample: held = −k_s · deflection + noise, in the tool frame, in place."""
    for i in range(3):
        held_N[i] = neg_stiffness_N_per_m * deflection_m[i] + noise_N[i]
