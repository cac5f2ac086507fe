"""gymnasium environments: an agent is the controller, one 300 Hz tick per step.

Needs the optional extra ``ddarm[gym]`` (gymnasium). ``import ddarm`` registers the tasks'
ids (:mod:`ddarm.integrations.gym_registration`)::

    import ddarm
    import gymnasium

    env = gymnasium.make("ddarm/Insert-v0", action="impedance")
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

This module holds the base environment (:class:`DdarmEnv`) and the force task
(:class:`DdarmForceEnv`, ``ddarm/Force-v0``); the sliding and insertion tasks are in
:mod:`ddarm.integrations.gym_tasks`, the action spaces in :mod:`ddarm.integrations.gym_actions`.

**Action**: normalized, each component in [−1, 1] (beyond: clipped), of the space chosen by
``action=`` (``"force"``, ``"wrench"``, ``"impedance"``: :mod:`~ddarm.integrations.gym_actions`);
``env.unwrapped.action_scale`` maps it to physical units. The loop adds gravity compensation,
as for a shipped law. An action must be of the space's shape and of real numbers: another
shape, strings, complex numbers or booleans raise a ``ValueError`` naming the space.

**Observation**: what the controller sees (:class:`~ddarm.sensing.Observation`) and the
reference at the tick, one float64 vector laid out by :data:`OBSERVATION_FIELDS`: resolver
readings, averaged joint velocities, the tool position and velocity from the model, the held
force sample in world, its age, the commanded force magnitude and direction, and the reference
position. Every bound is finite (:func:`observation_bounds`); a reading beyond its bound is
clipped to it.

**Reward**: the task's (the force task: ``−|f_ref − f_meas|`` [N], the commanded force
magnitude against the measured force along the reference direction). Pass ``reward=`` a
function ``(obs, ref) -> float`` of the :class:`~ddarm.sensing.Observation` and
:class:`~ddarm.run.reference.ReferenceSample` to replace it (the task's ends still apply).

**End**: an instability or a non-finite command terminates the episode (``terminated``, the
error in ``info["error"]``, the reward :attr:`DdarmEnv.failure_reward`), and so does a task's
own end (an insertion's success); the scenario's duration truncates it (``truncated``, reward
0). There is no reading after the tick that ends an episode, so that step returns the last
observation again.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Callable
from typing import Any, ClassVar

import mujoco
import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("ddarm.integrations.gym needs gymnasium: pip install 'ddarm[gym]'") from exc

from ddarm.control import Mode
from ddarm.control.controller import Command, ReferenceSample
from ddarm.control.position import PositionGains
from ddarm.errors import RunFailedError, ScenarioError
from ddarm.integrations.gym_actions import ActionMap, ActionScale, ActionScales, ActionSetup
from ddarm.integrations.gym_actions import make_action as _make_action
from ddarm.integrations.gym_registration import register_envs
from ddarm.results.runlog import RunLog
from ddarm.run.loop import Simulation
from ddarm.scenario import ResolvedScenario, load_scenario
from ddarm.sensing import Observation

#: The force range a reading is clipped to by default [N]: the largest force a scenario may
#: command (``reference.force.segments.force_N``). The simulated sensor is a spring and has
#: no range of its own; this one makes it saturate as a real sensor does.
FORCE_RANGE_N = 500.0


def observation_fields(n_joints: int = 6) -> tuple[tuple[str, int, str], ...]:
    """The observation vector's fields for an arm of ``n_joints``: (name, length, unit)."""
    units = "rad, rad, m, rad, rad, rad" if n_joints == 6 else "rad"
    return (
        ("q", n_joints, units),
        ("qd", n_joints, "rad/s or m/s" if n_joints == 6 else "rad/s"),
        ("x_tool_world_m", 3, "m"),
        ("xd_tool_world_m_s", 3, "m/s"),
        ("f_world_N", 3, "N"),
        ("force_age_s", 1, "s"),
        ("force_ref_N", 1, "N"),
        ("force_direction_world", 3, "-"),
        ("x_ref_world_m", 3, "m"),
    )


#: The observation vector's fields on the DD Arm II (an env's own: ``env.observation_fields``).
OBSERVATION_FIELDS = observation_fields(6)
OBSERVATION_SIZE = sum(n for _, n, _ in OBSERVATION_FIELDS)

Reward = Callable[[Observation, ReferenceSample], float]


def force_error_reward(obs: Observation, ref: ReferenceSample) -> float:
    """−|f_ref − f_meas| [N] along the reference direction (the force task's reward)."""
    return -abs(ref.force_N - float(ref.force_direction_world.dot(obs.f_world_N)))


def observation_bounds(sim: Simulation, force_range_N: float) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the observation vector of ``sim``'s arm, every bound finite:

    - ``q``: each joint's range in the model (an unlimited hinge: ±2π);
    - ``qd``: a joint's whole range per tick (range width × the loop's rate): an averaged
      velocity (eq. 6.11) cannot pass it, and a true one beyond it crosses the range in a tick;
    - ``x_tool_world_m``, ``x_ref_world_m``: the workspace's box, the first joint's anchor ±
      the reach (the chain's joint-to-joint lengths to the tool tip at the start, plus each
      slide's travel, plus 1 cm), which no point of the arm passes (triangle inequality);
    - ``xd_tool_world_m_s``: the workspace's diameter per tick;
    - ``f_world_N``, ``force_ref_N``: ±``force_range_N`` (the simulated sensor has no range:
      this is the declared one);
    - ``force_age_s``: 0 to the scenario's duration; ``force_direction_world``: ±1.
    """
    m, lay = sim.plant.model, sim.plant.layout
    rate = 1.0 / sim.period_s
    joints = m.dof_jntid[lay.arm_dof]
    lo_q = np.empty(len(joints))
    hi_q = np.empty(len(joints))
    slide_travel = 0.0
    for i, j in enumerate(joints):
        slide = m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
        if m.jnt_limited[j]:
            lo_q[i], hi_q[i] = m.jnt_range[j]
        else:
            span = 1.0 if slide else 2.0 * math.pi
            lo_q[i], hi_q[i] = -span, span
        if slide:
            slide_travel += hi_q[i] - lo_q[i]
    qd_max = (hi_q - lo_q) * rate
    d = mujoco.MjData(m)
    d.qpos[:] = sim.plant.data.qpos
    mujoco.mj_kinematics(m, d)
    anchors = [d.xanchor[j] for j in joints] + [d.site_xpos[lay.tool_site]]
    reach = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(anchors))
    reach += slide_travel + 0.01
    base = anchors[0]
    box_lo, box_hi = base - reach, base + reach
    v_max = np.full(3, 2.0 * reach * rate)
    f = np.full(3, force_range_N)
    low = np.concatenate([lo_q, -qd_max, box_lo, -v_max, -f, [0.0, -force_range_N],
                          -np.ones(3), box_lo])  # fmt: skip
    high = np.concatenate([hi_q, qd_max, box_hi, v_max, f, [sim.n_ticks * sim.period_s,
                           force_range_N], np.ones(3), box_hi])  # fmt: skip
    return low, high


class DdarmEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """One scenario as an episode; the agent is the controller (see the module docstring).

    ``action`` names the action space (:data:`~ddarm.integrations.gym_actions.ACTIONS`),
    ``scales`` its physical ranges (the task's :attr:`default_scales` where None),
    ``damping_ratio`` the impedance's ζ, ``force_range_N`` the force readings' bound. A task
    subclasses it: its scenario, scales, reward (:meth:`task_reward`) and ends
    (:meth:`task_end`), and what it draws at a reset (:meth:`draw_start`).
    """

    metadata = {"render_modes": []}  # noqa: RUF012 - gymnasium declares it an attribute
    #: the task's scenario where none is given
    default_scenario: ClassVar[str] = "ch6_fig6_2_integral"
    #: its action ranges
    default_scales: ClassVar[ActionScales] = ActionScales()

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
    ) -> None:
        if scenario is None:
            scenario = self.default_scenario
        resolved = (
            scenario
            if isinstance(scenario, ResolvedScenario)
            else load_scenario(scenario, overrides)
        )
        force = resolved.scenario.reference.force
        axes = "z"
        if force is not None:
            if not isinstance(force.direction, str):
                why = 'the gym environment acts on world axes: name the direction as one ("-z")'
                raise ScenarioError(resolved.source, [("reference.force.direction", why)])
            axes = force.axes or force.direction[1]
        if not (np.isfinite(damping_ratio) and damping_ratio >= 0):
            raise ValueError(f"damping_ratio: expected a number ≥ 0, got {damping_ratio!r}")
        if not (np.isfinite(force_range_N) and force_range_N > 0):
            raise ValueError(f"force_range_N: expected a positive number, got {force_range_N!r}")
        #: the force-controlled world axes, as indices (x 0, y 1, z 2)
        self.axes = np.array(["xyz".index(a) for a in sorted(axes)])
        self.sim = Simulation(resolved)
        lay = self.sim.plant.layout
        #: this arm's observation fields (:func:`observation_fields`; seven joints: 31 values)
        self.observation_fields = observation_fields(lay.n_arm)
        position = getattr(resolved.gains, "position", None)
        mask = np.zeros(3, dtype=bool)
        mask[self.axes] = True
        wrist = lay.dof_names[lay.arm_dof][lay.force_joints :]
        self.scales = scales if scales is not None else self.default_scales
        self.action_map: ActionMap = _make_action(
            action,
            ActionSetup(
                force_axes=mask,
                position=position if isinstance(position, PositionGains) else PositionGains(),
                scales=self.scales,
                wrist_joints=tuple(wrist),
                arm_mass_kg=np.diag(self.sim.arm.arm_inertia(self.sim.q0)).copy(),
                damping_ratio=float(damping_ratio),
            ),
        )
        #: how the normalized action maps to physical units (names, units, the values at ±1)
        self.action_scale: ActionScale = self.action_map.scale
        self.reward_fn: Reward = reward or self.task_reward
        n = len(self.action_scale.names)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float64)
        low, high = observation_bounds(self.sim, float(force_range_N))
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._low, self._high = low, high
        self._obs: Observation | None = None
        self._last = np.zeros(len(low))

    # -- a task's parts -----------------------------------------------------------------------
    @property
    def failure_reward(self) -> float:
        """The reward of the step an instability or a non-finite command ends: the worst
        force error the action allows (−``scales.force_N``)."""
        return -self.scales.force_N

    def task_reward(self, obs: Observation, ref: ReferenceSample) -> float:
        """The task's reward after a tick (the force task: :func:`force_error_reward`)."""
        return force_error_reward(obs, ref)

    def task_end(self, obs: Observation, ref: ReferenceSample) -> tuple[bool, dict[str, Any]]:
        """Whether the task ends (terminated) after a tick, and what it adds to ``info``;
        called before the reward. The force task: never, nothing."""
        return False, {}

    def draw_start(self) -> dict[str, Any]:
        """Draw the episode's start from ``self.np_random`` at a reset (the scenario's start
        keys to move, :meth:`~ddarm.run.loop.Simulation.set_start`); the force task: none."""
        return {}

    # -- gymnasium's ----------------------------------------------------------------------------
    def _ref(self) -> ReferenceSample:
        return self.sim.reference_schedule.sample(self.sim.tick)

    @staticmethod
    def flatten(obs: Observation, ref: ReferenceSample) -> np.ndarray:
        """The observation vector of :data:`OBSERVATION_FIELDS` (not clipped)."""
        return np.concatenate(
            [
                obs.q, obs.qd, obs.x_tool_world_m, obs.xd_tool_world_m_s, obs.f_world_N,
                [obs.force_age_s, ref.force_N], ref.force_direction_world, ref.x_world_m,
            ]
        )  # fmt: skip

    def _vector(self, obs: Observation, ref: ReferenceSample) -> np.ndarray:
        return np.clip(self.flatten(obs, ref), self._low, self._high)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new episode from the scenario's start (moved by the task's draw); ``seed`` draws
        the start and the force sensor's noise (the same seed, the same episode)."""
        super().reset(seed=seed)
        start = self.draw_start()
        if start:
            self.sim.set_start(**start)
        run_seed = seed if seed is not None else int(self.np_random.integers(2**31 - 1))
        self._obs = self.sim.reset(run_seed)
        self.sim.external_mode = Mode.FORCE
        ref = self._ref()
        self._last = self._vector(self._obs, ref)
        return self._last.copy(), {"t_s": 0.0, **start}

    def check_action(self, action: Any) -> np.ndarray:
        """``action`` as the action space's float64 array; a ValueError naming the space
        where it is not one (a wrong shape, strings, complex numbers, booleans). Values
        beyond [−1, 1] are clipped (by :meth:`command`), not refused (an agent's exploration)."""
        space = self.action_space
        try:
            a = np.asarray(action)
        except Exception as exc:  # ragged nesting, an object numpy cannot read
            raise ValueError(
                f"action: expected an array in {space}, got {action!r}: {exc}"
            ) from None
        if a.dtype.kind not in "iuf":
            raise ValueError(
                f"action: expected real numbers (float64) in {space}, got dtype {a.dtype} "
                f"({action!r})"
            )
        if a.shape != space.shape:
            raise ValueError(
                f"action: expected shape {space.shape} ({', '.join(self.action_scale.names)}) "
                f"in {space}, got shape {a.shape}"
            )
        return a.astype(np.float64)  # a NaN passes: the loop ends the episode on it

    def command(self, action: np.ndarray, obs: Observation, ref: ReferenceSample) -> Command:
        """The loop's command for the normalized ``action`` (:meth:`check_action`, then
        clipped and scaled by :attr:`action_scale`)."""
        u = self.action_scale.to_physical(self.check_action(action))
        return self.action_map.command(u, obs, ref)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        ref = self._ref()
        try:
            nxt = self.sim.step(self.command(action, self._obs, ref))
        except RunFailedError as exc:  # the last reading stands for the state it left
            self._obs = None
            info = {"error": str(exc), "t_s": ref.t_s}
            return self._last.copy(), self.failure_reward, True, False, info
        if nxt is None:  # the scenario's duration: no reading after the last tick
            self._obs = None
            return self._last.copy(), 0.0, False, True, {"t_s": ref.t_s}
        self._obs = nxt
        nref = self._ref()
        self._last = self._vector(nxt, nref)
        terminated, extra = self.task_end(nxt, nref)
        reward = float(self.reward_fn(nxt, nref))
        if terminated:
            self._obs = None
        return self._last.copy(), reward, terminated, False, {"t_s": nref.t_s, **extra}

    def log(self) -> RunLog:
        """The episode so far as a run log (arrays, metrics, provenance)."""
        return self.sim.log()


class DdarmForceEnv(DdarmEnv):
    """``ddarm/Force-v0``: hold the scenario's force on its force axes (reward
    :func:`force_error_reward`); any scenario whose force direction is a world axis.

    ``max_force_N`` is the force at a = ±1 (``scales.force_N``; 200 N where neither is given).
    """

    default_scales = ActionScales(force_N=200.0)

    def __init__(
        self,
        scenario: ResolvedScenario | str | os.PathLike[str] | None = None,
        overrides: dict[str, Any] | list[str] | None = None,
        *,
        reward: Reward | None = None,
        max_force_N: float | None = None,
        action: str = "force",
        scales: ActionScales | None = None,
        damping_ratio: float = 1.0,
        force_range_N: float = FORCE_RANGE_N,
    ) -> None:
        scales = scales or self.default_scales
        if max_force_N is not None:
            scales = ActionScales(**{**vars(scales), "force_N": float(max_force_N)})
        super().__init__(
            scenario, overrides, action=action, reward=reward, scales=scales,
            damping_ratio=damping_ratio, force_range_N=force_range_N,
        )  # fmt: skip

    @property
    def max_force_N(self) -> float:
        """The force at a = ±1 [N]."""
        return self.scales.force_N


#: The id gymnasium knows the force task by.
ENV_ID = "ddarm/Force-v0"
register_envs()
