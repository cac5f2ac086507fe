"""Hybrid force/position control: a force law on the selected world axes, Cartesian PD on the
others and joint PD on the wrist. Every explicit force and impedance law derives from this."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from ddarm.control.controller import Command, Controller, Mode
from ddarm.control.filters import DiscreteFilter
from ddarm.control.position import PositionGains, PositionLaw
from ddarm.reference import ReferenceSample
from ddarm.sensing import Observation


class HybridController(Controller):
    """f = (I − S) f_pos + S f_force, with S = diag(selected axes) from the reference.

    Subclasses implement :meth:`force_command`, the force law along the selected axes, given
    the commanded force vector f_c = f_c n [N] (n the reference direction).
    """

    mode = Mode.FORCE

    def __init__(self, position: PositionGains, period_s: float) -> None:
        self.period_s = period_s
        self._position = PositionLaw(position)
        self._sel_src: np.ndarray | None = None
        self._S = np.zeros((3, 3))
        self._free = np.eye(3)

    def _selection(self, mask: np.ndarray) -> None:
        if mask is not self._sel_src:
            self._sel_src = mask
            self._S = np.diag(mask)
            self._free = np.eye(3) - self._S

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        self._selection(ref.force_axes)
        f_pos, tau = self._position(obs, ref)
        f_c = ref.force_N * ref.force_direction_world
        f = self._free.dot(f_pos)
        f += self._S.dot(self.force_command(obs, ref, f_c))
        return Command(f, tau)

    @abstractmethod
    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        """Cartesian force (3,) [N] of the force law; only its selected axes are used."""


class ExplicitForceLaw:
    """f = K_ff f_c + K_fp (f_c − f_m) + K_fi ∫(f_c − f_m) dt − K_v ẋ  (eqs. 3.1-3.3) [N].

    The gains are plain floats so the supervisor can blend them (Fig. 6.13); the integral is
    the ZOH discretization of 1/s at the loop period (scipy.signal); with ``anti_windup_N``
    the integral term K_fi ∫e is held within ±anti_windup_N (off by default: the thesis'
    integrator winds up during impacts, and the reproductions must show it).
    """

    def __init__(
        self,
        k_ff: float,
        k_fp: float,
        k_fi: float,
        kv_Ns_per_m: float,
        period_s: float,
        anti_windup_N: float | None = None,
    ) -> None:
        self.k_ff, self.k_fp, self.k_fi, self.kv = k_ff, k_fp, k_fi, kv_Ns_per_m
        self.anti_windup_N = anti_windup_N
        self._integrator = DiscreteFilter([1.0], [1.0, 0.0], period_s)
        self.integral = np.zeros(3)  # ∫(f_c − f_m) dt [N·s]

    def reset(self) -> None:
        self._integrator.reset()
        self.integral = np.zeros(3)

    def __call__(self, f_c: np.ndarray, f_m: np.ndarray, xd: np.ndarray) -> np.ndarray:
        e = f_c - f_m
        f = self.k_ff * f_c + self.k_fp * e
        if self.k_fi != 0.0:
            self.integral = self._integrator.step(e)
            if self.anti_windup_N is not None:  # clamp the integral and the integrator's state
                lim = self.anti_windup_N / abs(self.k_fi)
                np.clip(self.integral, -lim, lim, out=self.integral)
                np.clip(self._integrator.state, -lim, lim, out=self._integrator.state)
            f += self.k_fi * self.integral
        f -= self.kv * xd
        return f


class ExplicitForceController(HybridController):
    """A hybrid controller whose force law is an :class:`ExplicitForceLaw` (P, I, PI)."""

    core: ExplicitForceLaw

    def reset(self) -> None:
        self.core.reset()

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        return self.core(f_c, obs.f_world_N, obs.xd_tool_world_m_s)
