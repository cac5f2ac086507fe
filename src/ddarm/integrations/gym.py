"""A gymnasium environment: an agent commands the force, one 300 Hz tick per step.

Needs the optional extra ``ddarm[gym]`` (gymnasium). ::

    from ddarm.integrations.gym import DdarmForceEnv

    env = DdarmForceEnv("ch6_fig6_2_integral")
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

**Action**: the commanded Cartesian force [N] on the scenario's force-controlled world axes
(``reference.force.axes``, else the axis of its direction), in x, y, z order, within
±``max_force_N``. The other axes are held by the Cartesian PD of the scenario's law (its
``position`` gains, else the defaults), the wrist by its joint PD, and the loop adds gravity
compensation, exactly as for a shipped force law (:class:`~ddarm.control.HybridController`).
An action must be of the action space's shape and of real numbers: another shape, strings,
complex numbers or booleans raise a ``ValueError`` naming the space (values beyond the bounds
are clipped).

**Observation**: what the controller sees (:class:`~ddarm.sensing.Observation`) and the
reference at the tick, flattened into one float64 vector laid out by
:data:`OBSERVATION_FIELDS`: resolver readings, averaged joint velocities, the tool position
and velocity from the model, the held force sample in world, its age, the commanded force
magnitude and direction, and the reference position.

**Reward**: ``−|f_ref − f_meas|`` [N], the commanded force magnitude against the measured
force along the reference direction. Pass ``reward=`` a function ``(obs, ref) -> float`` of
the :class:`~ddarm.sensing.Observation` and :class:`~ddarm.run.reference.ReferenceSample` to
replace it.

**End**: an instability or a non-finite command terminates the episode (``terminated``, the
error in ``info["error"]``, reward −``max_force_N``); the scenario's duration truncates it
(``truncated``, reward 0). There is no reading after the tick that ends an episode, so that
step returns the last observation again.

It is registered with gymnasium as ``ddarm/Force-v0``:
``gymnasium.make("ddarm.integrations.gym:ddarm/Force-v0", scenario="press_soft")`` imports this
module and builds it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("ddarm.integrations.gym needs gymnasium: pip install 'ddarm[gym]'") from exc

from ddarm.control import Command, Mode
from ddarm.control.controller import ReferenceSample
from ddarm.control.position import PositionGains, PositionLaw
from ddarm.errors import RunFailedError, ScenarioError
from ddarm.results.runlog import RunLog
from ddarm.run.loop import Simulation
from ddarm.scenario import ResolvedScenario, load_scenario
from ddarm.sensing import Observation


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
    """−|f_ref − f_meas| [N] along the reference direction (the default reward)."""
    return -abs(ref.force_N - float(ref.force_direction_world.dot(obs.f_world_N)))


class DdarmForceEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """One scenario as an episode; the agent is the force law (see the module docstring)."""

    metadata = {"render_modes": []}  # noqa: RUF012 - gymnasium declares it an attribute

    def __init__(
        self,
        scenario: ResolvedScenario | str | os.PathLike[str],
        overrides: dict[str, Any] | list[str] | None = None,
        *,
        reward: Reward | None = None,
        max_force_N: float = 200.0,
    ) -> None:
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
        self.axes = np.array(["xyz".index(a) for a in sorted(axes)])
        self.sim = Simulation(resolved)
        #: this arm's observation fields (:func:`observation_fields`; seven joints: 31 values)
        self.observation_fields = observation_fields(self.sim.plant.layout.n_arm)
        size = sum(n for _, n, _ in self.observation_fields)
        position = getattr(resolved.gains, "position", None)
        self._position = PositionLaw(
            position if isinstance(position, PositionGains) else PositionGains()
        )
        self._mask = np.zeros(3)
        self._mask[self.axes] = 1.0
        self.reward_fn: Reward = reward or force_error_reward
        self.max_force_N = float(max_force_N)
        self.action_space = spaces.Box(
            -self.max_force_N, self.max_force_N, shape=(len(self.axes),), dtype=np.float64
        )
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        self._obs: Observation | None = None
        self._last = np.zeros(size)

    def _ref(self) -> ReferenceSample:
        return self.sim.reference_schedule.sample(self.sim.tick)

    @staticmethod
    def flatten(obs: Observation, ref: ReferenceSample) -> np.ndarray:
        """The observation vector of :data:`OBSERVATION_FIELDS`."""
        return np.concatenate(
            [
                obs.q, obs.qd, obs.x_tool_world_m, obs.xd_tool_world_m_s, obs.f_world_N,
                [obs.force_age_s, ref.force_N], ref.force_direction_world, ref.x_world_m,
            ]
        )  # fmt: skip

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new episode from the scenario's start; ``seed`` draws the force sensor's noise
        (the same seed, the same episode)."""
        super().reset(seed=seed)
        run_seed = seed if seed is not None else int(self.np_random.integers(2**31 - 1))
        self._obs = self.sim.reset(run_seed)
        self.sim.external_mode = Mode.FORCE
        self._last = self.flatten(self._obs, self._ref())
        return self._last.copy(), {"t_s": 0.0}

    def check_action(self, action: Any) -> np.ndarray:
        """``action`` as the action space's float64 array; a ValueError naming the space
        where it is not one (a wrong shape, strings, complex numbers, booleans). Values
        beyond ±``max_force_N`` are clipped, not refused (an agent's exploration)."""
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
                f"action: expected shape {space.shape} (the force on axes "
                f"{''.join('xyz'[i] for i in self.axes)}) in {space}, got shape {a.shape}"
            )
        return a.astype(np.float64)  # a NaN passes: the loop ends the episode on it

    def command(self, action: np.ndarray, obs: Observation, ref: ReferenceSample) -> Command:
        """The loop's command for ``action`` (:meth:`check_action`): the force on the force
        axes, PD elsewhere."""
        a = self.check_action(action)
        f_pos, tau = self._position(obs, ref)
        f = f_pos.copy()
        f[self.axes] = np.clip(a, -self.max_force_N, self.max_force_N)
        return Command(f, tau)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        ref = self._ref()
        try:
            nxt = self.sim.step(self.command(action, self._obs, ref))
        except RunFailedError as exc:  # the last reading stands for the state it left
            self._obs = None
            info = {"error": str(exc), "t_s": ref.t_s}
            return self._last.copy(), -self.max_force_N, True, False, info
        if nxt is None:  # the scenario's duration: no reading after the last tick
            self._obs = None
            return self._last.copy(), 0.0, False, True, {"t_s": ref.t_s}
        self._obs = nxt
        nref = self._ref()
        self._last = self.flatten(nxt, nref)
        reward = float(self.reward_fn(nxt, nref))
        return self._last.copy(), reward, False, False, {"t_s": nref.t_s}

    def log(self) -> RunLog:
        """The episode so far as a run log (arrays, metrics, provenance)."""
        return self.sim.log()


#: The id gymnasium knows the environment by.
ENV_ID = "ddarm/Force-v0"
if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="ddarm.integrations.gym:DdarmForceEnv")
