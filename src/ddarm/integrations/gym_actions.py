"""The gymnasium environments' action spaces, chosen by keyword: ``"force"``, ``"wrench"`` and
``"impedance"``. An agent's action is normalized, each component in [−1, 1] (values beyond are
clipped); :class:`ActionScale` maps it to physical units and :class:`ActionMap` turns it into
the loop's :class:`~ddarm.control.Command` (the Cartesian force at the tool tip and joint
torques; the loop adds τ = J_vᵀ f + τ_cmd + g(q)).

- ``"force"`` (3 components, world x, y, z): on the task's force axes the commanded force
  f_i = a_i F_max [N]; on the other axes a position target offset δ_i = a_i δ_max [m] from
  the reference, held by the scenario law's Cartesian PD (its ``position`` gains);
- ``"wrench"`` (3 + wrist components): the Cartesian force f = a F_max [N] on every world
  axis, no position law, and on an arm whose wrist is held in joint space (the DD Arm II:
  joints j4-j6 under a joint PD) torques τ_w = a τ_max [N·m] added to that PD's. They are joint
  torques, not a Cartesian moment: the DD Arm II's laws drive the tool tip's position through
  J_vᵀ and hold the wrist's angles, so a wrist torque moves the wrist's equilibrium by
  τ_w / K_w (K_w: the wrist's PD stiffness, 50 N·m/rad by default). An arm whose force drives
  every joint (the Panda, its orientation held by the loop's posture law) has no wrist part;
- ``"impedance"`` (6 components): a stiffness per world axis, K_i in [K_min, K_max] [N/m] on
  a geometric scale, K_i = K_min (K_max / K_min)^((a_i + 1) / 2), then the ``"force"``
  action's targets (offsets on the position axes, the force on the force axes). Each axis
  is the thesis' impedance law (eq. 6.5 with Λ M⁻¹ = 1): f_i = f_i,c + K_i (x_i,r + δ_i − x_i)
  + D_i (ẋ_i,r − ẋ_i), with D_i = 2 ζ √(K_i m_i) for the damping ratio ζ and the arm's mass
  m_i along the axis (the diagonal of the Cartesian inertia of the joints the force drives,
  the wrist rigid, :meth:`~ddarm.dynamics.ArmModel.arm_inertia`, at the start pose). On a
  force axis the stiffness acts about the reference position (x_c = x_r + f_c / K in the
  thesis' form), the compliance the force rides on.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ddarm.control.controller import Command, ReferenceSample
from ddarm.control.position import PositionGains, PositionLaw
from ddarm.errors import UnknownNameError
from ddarm.sensing import Observation

AXES = "xyz"


@dataclass(frozen=True)
class ActionScales:
    """A task's physical ranges for the normalized actions (each at a = ±1)."""

    force_N: float = 50.0  # the commanded force on an axis [N]
    offset_m: float = 0.01  # a position target's offset from the reference [m]
    wrist_torque_Nm: float = 1.0  # a wrist joint's added torque [N·m]
    stiffness_min_N_per_m: float = 10.0  # the impedance's stiffness at a = −1 [N/m]
    stiffness_max_N_per_m: float = 5000.0  # and at a = +1 [N/m]

    def __post_init__(self) -> None:
        for name in ("force_N", "offset_m", "wrist_torque_Nm", "stiffness_min_N_per_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"ActionScales.{name}: expected a positive number, got {value!r}")
        if not (np.isfinite(self.stiffness_max_N_per_m) and self.stiffness_max_N_per_m > (
            self.stiffness_min_N_per_m
        )):  # fmt: skip
            raise ValueError(
                "ActionScales.stiffness_max_N_per_m: expected more than stiffness_min_N_per_m "
                f"({self.stiffness_min_N_per_m!r}), got {self.stiffness_max_N_per_m!r}"
            )


@dataclass(frozen=True)
class ActionScale:
    """How each component of a normalized action maps to its physical value: linear,
    ``low + (a + 1) / 2 (high − low)``, or geometric where ``geometric`` is set,
    ``low (high / low)^((a + 1) / 2)``."""

    names: tuple[str, ...]
    units: tuple[str, ...]
    low: tuple[float, ...]  # the physical value at a = −1
    high: tuple[float, ...]  # at a = +1
    geometric: tuple[bool, ...]

    def to_physical(self, a: np.ndarray) -> np.ndarray:
        """The physical values (n,) of a normalized action (n,), clipped to [−1, 1] first."""
        u = (np.clip(a, -1.0, 1.0) + 1.0) / 2.0
        lo, hi = np.array(self.low), np.array(self.high)
        geo = np.array(self.geometric)
        linear = lo + u * (hi - lo)
        if not geo.any():
            return linear
        return np.where(geo, lo * (hi / np.where(geo, lo, 1.0)) ** u, linear)

    def table(self) -> list[tuple[str, str, float, float, str]]:
        """One row per component: (name, unit, value at −1, value at +1, scale)."""
        return [
            (n, u, lo, hi, "geometric" if g else "linear")
            for n, u, lo, hi, g in zip(
                self.names, self.units, self.low, self.high, self.geometric, strict=True
            )
        ]


@dataclass(frozen=True)
class ActionSetup:
    """What an action map needs of its environment."""

    force_axes: np.ndarray  # (3,) bool: the task's force-controlled world axes
    position: PositionGains  # the scenario law's Cartesian and wrist PD gains
    scales: ActionScales
    #: the joints held in joint space (the DD Arm II: j4, j5, j6; none on the Panda)
    wrist_joints: tuple[str, ...]
    arm_mass_kg: np.ndarray  # (3,) the arm's mass along each world axis at the start [kg]
    damping_ratio: float = 1.0  # ζ of the impedance's damping


class ActionMap(ABC):
    """A normalized action (the space's shape) to the loop's :class:`Command`."""

    keyword: ClassVar[str]

    def __init__(self, setup: ActionSetup) -> None:
        self.setup = setup
        self.force_axes = np.asarray(setup.force_axes, dtype=bool)
        self._position = PositionLaw(setup.position)
        self.scale = self._scale()

    @abstractmethod
    def _scale(self) -> ActionScale: ...

    @abstractmethod
    def command(self, u: np.ndarray, obs: Observation, ref: ReferenceSample) -> Command:
        """The command for the physical action ``u`` (:meth:`ActionScale.to_physical`)."""

    def _targets_scale(self) -> tuple[list[str], list[str], list[float]]:
        """The ``"force"`` action's targets: (names, units, values at +1) in x, y, z order."""
        s = self.setup.scales
        names, units, high = [], [], []
        for i, axis in enumerate(AXES):
            if self.force_axes[i]:
                names.append(f"force_{axis}_N")
                units.append("N")
                high.append(s.force_N)
            else:
                names.append(f"offset_{axis}_m")
                units.append("m")
                high.append(s.offset_m)
        return names, units, high

    def _held(self, obs: Observation, ref: ReferenceSample) -> tuple[np.ndarray, np.ndarray]:
        """The PD's Cartesian force (3,) about ``ref`` and its wrist torques (joints,)."""
        return self._position(obs, ref)


class ForceAction(ActionMap):
    """``"force"``: the force on the force axes, position target offsets elsewhere."""

    keyword = "force"

    def _scale(self) -> ActionScale:
        names, units, high = self._targets_scale()
        return ActionScale(
            tuple(names), tuple(units), tuple(-h for h in high), tuple(high), (False,) * 3
        )

    def command(self, u: np.ndarray, obs: Observation, ref: ReferenceSample) -> Command:
        fa = self.force_axes
        moved = ref._replace(x_world_m=ref.x_world_m + np.where(fa, 0.0, u))
        f, tau = self._held(obs, moved)
        f[fa] = u[fa]
        return Command(f, tau)


class WrenchAction(ActionMap):
    """``"wrench"``: the Cartesian force on every axis, and torques added to the held wrist's
    joint PD."""

    keyword = "wrench"

    def _scale(self) -> ActionScale:
        s, wrist = self.setup.scales, self.setup.wrist_joints
        n = len(wrist)
        names = (*(f"force_{a}_N" for a in AXES), *(f"tau_{j}_Nm" for j in wrist))
        high = (s.force_N,) * 3 + (s.wrist_torque_Nm,) * n
        return ActionScale(
            names, ("N",) * 3 + ("N·m",) * n, tuple(-h for h in high), high, (False,) * (3 + n)
        )

    def command(self, u: np.ndarray, obs: Observation, ref: ReferenceSample) -> Command:
        _, tau = self._held(obs, ref)
        n = len(self.setup.wrist_joints)
        if n:
            tau[len(tau) - n :] += u[3:]
        return Command(u[:3].copy(), tau)


class ImpedanceAction(ActionMap):
    """``"impedance"``: a stiffness per axis, then the ``"force"`` action's targets; the
    damping from the damping ratio, the stiffness and the arm's mass."""

    keyword = "impedance"

    def _scale(self) -> ActionScale:
        s = self.setup.scales
        names, units, high = self._targets_scale()
        return ActionScale(
            (*(f"stiffness_{a}_N_per_m" for a in AXES), *names),
            ("N/m",) * 3 + tuple(units),
            (s.stiffness_min_N_per_m,) * 3 + tuple(-h for h in high),
            (s.stiffness_max_N_per_m,) * 3 + tuple(high),
            (True,) * 3 + (False,) * 3,
        )

    def damping_Ns_per_m(self, stiffness_N_per_m: np.ndarray) -> np.ndarray:
        """D = 2 ζ √(K m) (3,) [N·s/m] for the stiffness K (3,) [N/m]."""
        return 2.0 * self.setup.damping_ratio * np.sqrt(stiffness_N_per_m * self.setup.arm_mass_kg)

    def command(self, u: np.ndarray, obs: Observation, ref: ReferenceSample) -> Command:
        fa = self.force_axes
        K, target = u[:3], u[3:]
        x_c = ref.x_world_m + np.where(fa, 0.0, target)
        f = K * (x_c - obs.x_tool_world_m) + self.damping_Ns_per_m(K) * (
            ref.xd_world_m_s - obs.xd_tool_world_m_s
        )
        f += np.where(fa, target, 0.0)
        _, tau = self._held(obs, ref)
        return Command(f, tau)


#: keyword -> its action map
ACTIONS: dict[str, type[ActionMap]] = {
    a.keyword: a for a in (ForceAction, WrenchAction, ImpedanceAction)
}


def make_action(keyword: str, setup: ActionSetup) -> ActionMap:
    """The action map of ``keyword`` (one of :data:`ACTIONS`)."""
    cls = ACTIONS.get(keyword)
    if cls is None:
        raise UnknownNameError("action space", str(keyword), ACTIONS)
    return cls(setup)
