"""The sliding and insertion tasks (``ddarm/Slide-v0``, ``ddarm/Insert-v0``), on the base
environment of :mod:`ddarm.integrations.gym` (its action spaces, observation and ends).

**Slide** (:class:`DdarmSlideEnv`, scenario ``contact_slide``): hold the reference's normal
force on the contact-rendered plane (μ = 0.3) while the tool follows the path along it. Per
tick the reward is

    r = −|f_ref − n·f_meas| / F_s − ‖P (x_ref − x)‖ / e_s

with n the reference direction (into the plane), P the projection on the position axes (along
the plane), F_s = :attr:`SlideParams.force_scale_N` and e_s = :attr:`SlideParams.path_scale_m`.
The episode ends (terminated, ``info["off_path"]``) when the tool is farther than
:attr:`SlideParams.max_path_error_m` from the path, with the reward of its remaining ticks at
the worst: ending early never pays.

**Insert** (:class:`DdarmInsertEnv`, scenario ``gym_insert``): a 10 mm peg starts 10 mm above
the chamfered hole (environment ``peg_hole``, 0.1 mm diametral clearance, 2.5 mm chamfer at
45°, 25 mm deep), moved laterally by a misalignment drawn at each ``reset(seed=...)``, uniform
over a disc of :attr:`InsertParams.max_misalignment_m` (within the chamfer). With d the
insertion depth (the hole's top face minus the peg's end face, from the controller's
kinematics), per tick

    r = k_d (d_k − d_{k−1}) − k_f max(0, ‖f_meas‖ − F_lim) (+ B at success, − B at escape)

with k_d = :attr:`InsertParams.progress_per_m`, k_f = :attr:`InsertParams.force_penalty_per_N`,
F_lim = :attr:`InsertParams.force_limit_N` and B = :attr:`InsertParams.success_bonus`. It
terminates with ``info["is_success"] = True`` once d ≥ :attr:`InsertParams.success_depth_m`,
and without (``info["escaped"]``) when the peg is farther than
:attr:`InsertParams.max_lateral_error_m` from the hole's axis.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ddarm.control.controller import ReferenceSample
from ddarm.errors import ScenarioError
from ddarm.integrations.gym import FORCE_RANGE_N, DdarmEnv, Reward
from ddarm.integrations.gym_actions import ActionScales
from ddarm.scenario import ResolvedScenario
from ddarm.sensing import Observation


def _check_positive(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{owner}.{name}: expected a positive number, got {value!r}")


@dataclass(frozen=True)
class SlideParams:
    """The sliding task's reward scales and its end."""

    force_scale_N: float = 10.0  # a normal force error of this costs 1 per tick [N]
    path_scale_m: float = 0.01  # a distance from the path of this costs 1 per tick [m]
    max_path_error_m: float = 0.02  # farther from the path ends the episode [m]

    def __post_init__(self) -> None:
        _check_positive("SlideParams", **vars(self))


class DdarmSlideEnv(DdarmEnv):
    """``ddarm/Slide-v0``: slide along the contact-rendered plane holding the normal force
    (see the module docstring). ``params`` sets the reward's scales and the end."""

    default_scenario: ClassVar[str] = "contact_slide"
    default_scales: ClassVar[ActionScales] = ActionScales(force_N=50.0, offset_m=0.01)

    def __init__(
        self,
        scenario: ResolvedScenario | str | os.PathLike[str] | None = None,
        overrides: dict[str, Any] | list[str] | None = None,
        *,
        action: str = "force",
        reward: Reward | None = None,
        scales: ActionScales | None = None,
        damping_ratio: float = 1.0,
        force_range_N: float = FORCE_RANGE_N,
        params: SlideParams | None = None,
    ) -> None:
        self.params = params or SlideParams()
        super().__init__(
            scenario, overrides, action=action, reward=reward, scales=scales,
            damping_ratio=damping_ratio, force_range_N=force_range_N,
        )  # fmt: skip
        self._along = ~self.action_map.force_axes  # the axes along the plane
        self._path_error_m = 0.0

    def _worst_step(self) -> float:
        p = self.params
        return -(self.scales.force_N / p.force_scale_N + p.max_path_error_m / p.path_scale_m)

    @property
    def failure_reward(self) -> float:
        """The worst reward of a tick for every tick left (ending early never pays)."""
        return self._worst_step() * (self.sim.n_ticks - self.sim.tick + 1)

    def normal_force_N(self, obs: Observation, ref: ReferenceSample) -> float:
        """The measured force along the reference direction, into the plane [N]."""
        return float(ref.force_direction_world.dot(obs.f_world_N))

    def task_end(self, obs: Observation, ref: ReferenceSample) -> tuple[bool, dict[str, Any]]:
        e = np.where(self._along, ref.x_world_m - obs.x_tool_world_m, 0.0)
        self._path_error_m = float(np.linalg.norm(e))
        off = self._path_error_m > self.params.max_path_error_m
        info = {
            "normal_force_N": self.normal_force_N(obs, ref),
            "path_error_m": self._path_error_m,
            "off_path": off,
        }
        return off, info

    def task_reward(self, obs: Observation, ref: ReferenceSample) -> float:
        p = self.params
        if self._path_error_m > p.max_path_error_m:
            return self.failure_reward
        force_error = abs(ref.force_N - self.normal_force_N(obs, ref))
        return -(force_error / p.force_scale_N + self._path_error_m / p.path_scale_m)


@dataclass(frozen=True)
class InsertParams:
    """The insertion task's start draw, reward and ends."""

    max_misalignment_m: float = 0.002  # the lateral start offset's largest [m] (chamfer: 2.5 mm)
    success_depth_m: float = 0.020  # the depth that ends the episode in success [m]
    progress_per_m: float = 1000.0  # reward per metre of depth gained (1 per mm)
    success_bonus: float = 50.0  # added at success (and taken at an escape)
    force_limit_N: float = 20.0  # a measured force beyond this is penalized [N]
    force_penalty_per_N: float = 0.05  # per newton beyond the limit, per tick
    max_lateral_error_m: float = 0.01  # farther from the hole's axis ends the episode [m]

    def __post_init__(self) -> None:
        _check_positive("InsertParams", **vars(self))
        if self.max_misalignment_m > 0.02:
            raise ValueError(
                "InsertParams.max_misalignment_m: expected at most 0.02 m (start.misalignment_m's "
                f"limit), got {self.max_misalignment_m!r}"
            )


class DdarmInsertEnv(DdarmEnv):
    """``ddarm/Insert-v0``: peg-in-hole from a misaligned start drawn per reset (see the
    module docstring). ``params`` sets the draw, the reward and the ends."""

    default_scenario: ClassVar[str] = "gym_insert"
    default_scales: ClassVar[ActionScales] = ActionScales(
        force_N=30.0, offset_m=0.003, wrist_torque_Nm=0.5
    )

    def __init__(
        self,
        scenario: ResolvedScenario | str | os.PathLike[str] | None = None,
        overrides: dict[str, Any] | list[str] | None = None,
        *,
        action: str = "force",
        reward: Reward | None = None,
        scales: ActionScales | None = None,
        damping_ratio: float = 1.0,
        force_range_N: float = FORCE_RANGE_N,
        params: InsertParams | None = None,
    ) -> None:
        self.params = params or InsertParams()
        super().__init__(
            scenario, overrides, action=action, reward=reward, scales=scales,
            damping_ratio=damping_ratio, force_range_N=force_range_N,
        )  # fmt: skip
        lay = self.sim.plant.layout
        sc = self.sim.resolved
        if lay.env_body < 0 or sc.scenario.plant.tool != "peg":
            why = "the insertion task needs the peg tool and a hole (environment 'peg_hole')"
            raise ScenarioError(sc.source, [("plant.environment", why)])
        #: the hole's top face centre in world (3,) [m]
        self.hole_top_world_m = self.sim.plant.data.xpos[lay.env_body].copy()
        depth = sc.scenario.plant.environment_params.hole_depth_m
        if depth is not None and depth < self.params.success_depth_m:
            raise ValueError(
                f"InsertParams.success_depth_m: expected at most the hole's depth ({depth} m), "
                f"got {self.params.success_depth_m!r}"
            )
        self.depth_m = self._prev_depth_m = 0.0
        self._success = self._escaped = False

    @property
    def failure_reward(self) -> float:
        """An instability's: the success bonus taken."""
        return -self.params.success_bonus

    def draw_start(self) -> dict[str, Any]:
        """The lateral misalignment, uniform over a disc of ``max_misalignment_m``."""
        r = self.params.max_misalignment_m * math.sqrt(float(self.np_random.random()))
        phi = 2.0 * math.pi * float(self.np_random.random())
        return {"misalignment_m": (r * math.cos(phi), r * math.sin(phi))}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = super().reset(seed=seed, options=options)
        assert self._obs is not None
        self.depth_m = self._prev_depth_m = self._depth(self._obs)
        self._success = self._escaped = False
        return obs, info

    def _depth(self, obs: Observation) -> float:
        return float(self.hole_top_world_m[2] - obs.x_tool_world_m[2])

    def task_end(self, obs: Observation, ref: ReferenceSample) -> tuple[bool, dict[str, Any]]:
        p = self.params
        self._prev_depth_m, self.depth_m = self.depth_m, self._depth(obs)
        lateral = float(np.linalg.norm(obs.x_tool_world_m[:2] - self.hole_top_world_m[:2]))
        self._success = self.depth_m >= p.success_depth_m
        self._escaped = lateral > p.max_lateral_error_m
        info = {
            "depth_m": self.depth_m,
            "lateral_error_m": lateral,
            "is_success": self._success,
            "escaped": self._escaped,
        }
        return self._success or self._escaped, info

    def task_reward(self, obs: Observation, ref: ReferenceSample) -> float:
        p = self.params
        r = p.progress_per_m * (self.depth_m - self._prev_depth_m)
        excess = float(np.linalg.norm(obs.f_world_N)) - p.force_limit_N
        r -= p.force_penalty_per_N * max(0.0, excess)
        if self._success:
            r += p.success_bonus
        elif self._escaped:
            r -= p.success_bonus
        return r
