"""The force sensor's torque channels: the moment about the tool tip.

The DD Arm II's LORD 15/50 sensor supplies eight strain gauges at 400 Hz (thesis §6.7.2), from
which it resolves three forces and three moments; the thesis' laws used the forces alone, and so
did ddarm until an insertion needed the moments (Whitney's jamming conditions are written in the
force and moment at the peg's tip). ddarm's sensor model carries the tool on three slides, which
turn it no more than a rigid wrist would, so there is no rotational spring to read: the moment is
taken where the force on the tool comes from, the tool's contacts.

At each force sample (the same instants as :class:`~ddarm.sensing.force_sensor.ForceSensor`'s)
the reading is the moment about the tool-tip site of the forces the tool applies on the
environment, in the world frame::

    m = Σ_c (p_c − x_tip) × f_c        [N·m]

over the contacts c of the tool's colliding geom, f_c the force on the environment at the
contact point p_c (MuJoCo's ``mj_contactForce``, turned from the contact frame to the world's).
That is an ideal F/T sensor's moment with the tool's weight and inertia removed, held between
samples as the force is, plus white noise on each tick's reading. Off the contacts it reads the
noise alone.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

#: The moment's noise stream: apart from the force sensor's, so that a run without the torque
#: channels is the same, bit for bit, as before they existed.
MOMENT_STREAM = 0x3031


class TipMomentSensor:
    """The torque channels of the force sensor; :meth:`bind` to a column, then
    :meth:`sample` at each force sample and :meth:`tick` once a tick."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        layout: Any,
        noise_Nm: float,
        n_ticks: int,
        seed: int,
    ) -> None:
        self.model = model
        self.geom = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "tool_tip"))
        self.site = int(layout.tool_site)
        self._rng = np.random.default_rng([seed, MOMENT_STREAM])
        self.noise_Nm = noise_Nm
        self._noise = self._rng.normal(0.0, noise_Nm, size=(n_ticks, 3))
        self._data = data
        self._column = np.zeros((0, 3))
        self._held = np.zeros(3)
        self._force6 = np.zeros(6)

    def bind(self, column: np.ndarray) -> None:
        """Read the plant's data into ``column`` (n, 3) [N·m]; the first sample now."""
        self._column = column
        self.sample()

    def moment_now(self) -> np.ndarray:
        """The moment (3,) [N·m] about the tool tip of the forces the tool applies on the
        environment, now (no noise)."""
        d = self._data
        tip = d.site_xpos[self.site]
        total = np.zeros(3)
        for i in range(d.ncon):
            c = d.contact[i]
            if c.geom1 != self.geom and c.geom2 != self.geom:
                continue
            mujoco.mj_contactForce(self.model, d, i, self._force6)
            # the force of geom1 on geom2 along the contact frame's rows (normal first)
            f_world = c.frame.reshape(3, 3).T @ self._force6[:3]
            on_env = f_world if c.geom1 == self.geom else -f_world
            total += np.cross(c.pos - tip, on_env)
        return total

    def sample(self) -> None:
        """Take a sample now (at the force sensor's instant); held until the next."""
        self._held = self.moment_now()

    def tick(self, k: int) -> np.ndarray:
        """Tick ``k``'s reading (3,) [N·m], written to row k of the column (a view)."""
        row = self._column[k]
        row[:] = self._held + self._noise[k]
        return row
