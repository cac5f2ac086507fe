"""The motors' side of a control tick, compiled with numba: the controller's command mapped
to joint torques, checked, clamped to the motor limits and written to ``MjData.ctrl``.

One call does what a dozen small numpy operations did (each about 0.5 µs from Python). No
``fastmath``: the arithmetic rounds as numpy's does.
"""

from __future__ import annotations

import numba
import numpy as np

#: :func:`command_torque`'s status: every torque within its limit, written as computed.
WITHIN_LIMITS = 0
#: :func:`command_torque`'s status: at least one torque was clamped to its limit.
CLAMPED = 1


@numba.njit(cache=True)
def command_torque(
    tau_joint_Nm: np.ndarray,
    gravity_Nm: np.ndarray,
    force_world_N: np.ndarray,
    J_tool_world: np.ndarray,
    limit_Nm: np.ndarray,
    force_joints: int,
    ctrl: np.ndarray,
    k: int,
    tau_out: np.ndarray,
    force_out: np.ndarray,
) -> int:
    """τ = τ_joint + g + J_vᵀ f, with the Cartesian force acting through the first
    ``force_joints`` joints only (on the DD Arm II joints 1-3: the wrist is held in joint
    space), clamped to ±``limit_Nm`` and written to ``ctrl`` and to row ``k`` of ``tau_out``
    (n, joints); the force is recorded in row ``k`` of ``force_out``.

    Returns :data:`WITHIN_LIMITS` or :data:`CLAMPED`; or −1 − j when τ_j is NaN or infinite,
    in which case nothing reaches ``ctrl`` (a non-finite torque never reaches the motors) and
    the bad value is left in ``tau_out[k, j]`` for the error message.
    """
    n = tau_joint_Nm.shape[0]
    status = WITHIN_LIMITS
    for j in range(n):
        t = tau_joint_Nm[j] + gravity_Nm[j]
        if j < force_joints:
            s = force_world_N[0] * J_tool_world[0, j] + force_world_N[1] * J_tool_world[1, j]
            t += s + force_world_N[2] * J_tool_world[2, j]
        if not np.isfinite(t):
            tau_out[k, j] = t
            return -1 - j
        if t > limit_Nm[j]:
            t = limit_Nm[j]
            status = CLAMPED
        elif t < -limit_Nm[j]:
            t = -limit_Nm[j]
            status = CLAMPED
        tau_out[k, j] = t
    for j in range(n):
        ctrl[j] = tau_out[k, j]
    for i in range(3):
        force_out[k, i] = force_world_N[i]
    return status
