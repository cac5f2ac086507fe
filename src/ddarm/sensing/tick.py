"""The tool reading through the controller's model at one control tick, compiled with numba.

Each small numpy operation costs about 0.5 µs from Python; this kernel does the pose,
J_v q̇ and the rotated, weight-compensated force in one call, writing straight into row ``k``
of the run's columns. The sensors' own kernels live with their classes
(:func:`~ddarm.sensing.resolver.quantize`, :func:`~ddarm.sensing.velocity.difference`,
:func:`~ddarm.sensing.force_sensor.hold_sample`); tests check each against its plain numpy
definition.

No ``fastmath``: every operation rounds as numpy's does, so runs stay bitwise reproducible.
"""

from __future__ import annotations

import numba
import numpy as np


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
