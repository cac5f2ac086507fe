"""A force law of one's own: proportional-integral explicit force control (thesis eq. 3.3).

    f = K_ff f_c + K_fp (f_c − f_m) + K_fi ∫(f_c − f_m) dt − K_v ẋ   [N]

along the scenario's force axes, with the shipped Cartesian PD on the other axes and the
wrist (that is what :class:`ddarm.HybridController` adds). Its integral is a plain rectangle
rule, to show that a law needs nothing of ddarm's internals.

Run it on any force scenario (from the repository; after ``ddarm example law DIR``, the file
is ``DIR/pi_force_law.py``)::

    ddarm run ch6_fig6_2_integral --controller examples/pi_force_law.py:PIForceLaw
    ddarm run ch6_fig6_2_integral --controller examples/pi_force_law.py:PIForceLaw \\
        --set controller.gains.k_fp=0.3

or name it in a controller file (``law = "pi_force_law.py:PIForceLaw"``, relative to that
file), or pass ``PIForceLaw()`` to ``ddarm.simulate(..., controller=...)``.
"""

from __future__ import annotations

from dataclasses import field

import numpy as np

import ddarm
from ddarm import HybridController, Observation, PositionGains, ReferenceSample
from ddarm.control.gains import check_range


@ddarm.gains
class PIGains:
    """The law's gains: a frozen dataclass (``@ddarm.gains``), validated by ddarm when a file
    sets them (unknown keys and wrong types are refused; ``__post_init__`` checks the ranges)."""

    k_ff: float = 0.0  # feedforward of the commanded force [-]
    k_fp: float = 0.2  # proportional gain on the force error [-]
    k_fi: float = 15.0  # integral gain on the force error [1/s]
    kv_Ns_per_m: float = 10.0  # active damping along the force axes [N·s/m]
    position: PositionGains = field(default_factory=PositionGains)  # the other axes

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("k_ff", 0.0, 5.0),
            ("k_fp", -1.0, 10.0),
            ("k_fi", 0.0, 500.0),
            ("kv_Ns_per_m", 0.0, 1000.0),
        ):
            check_range(name, getattr(self, name), lo, hi)


class PIForceLaw(HybridController):
    """PI explicit force control with feedforward and active damping (eq. 3.3)."""

    law = "pi_example"
    description = "PI explicit force control (eq. 3.3), a user's law from examples/"
    Gains = PIGains
    gains: PIGains

    def setup(self) -> None:
        self.integral_Ns = np.zeros(3)  # ∫(f_c − f_m) dt [N·s]

    def reset(self) -> None:
        self.integral_Ns[:] = 0.0

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        g = self.gains
        error_N = f_c - obs.f_world_N
        self.integral_Ns += error_N * self.period_s
        return (
            g.k_ff * f_c
            + g.k_fp * error_N
            + g.k_fi * self.integral_Ns
            - g.kv_Ns_per_m * obs.xd_tool_world_m_s
        )
