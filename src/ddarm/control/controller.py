"""The controller interface: gains in a frozen dataclass, state inside, ``compute`` per tick."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from enum import IntEnum
from typing import Any, ClassVar, NamedTuple

import numpy as np

from ddarm.control.loop_model import LoopModel
from ddarm.dynamics import ArmModel
from ddarm.sensing import Observation


class ReferenceSample(NamedTuple):
    """The references at one tick."""

    t_s: float
    force_N: float  # commanded force magnitude along ``force_direction_world``
    force_direction_world: np.ndarray  # (3,) unit vector into the environment
    force_axes: np.ndarray  # (3,) 1 on the force-controlled world axes, 0 elsewhere
    x_world_m: np.ndarray  # (3,) desired tool position
    xd_world_m_s: np.ndarray  # (3,) desired tool velocity
    wrist_rad: np.ndarray  # (3,) desired wrist joint angles
    #: (3, 3) the force selection S = n nᵀ of a direction off the world axes (position is
    #: then held on the plane across n, I − S); None: S = diag(force_axes)
    force_selection: np.ndarray | None = None


class Mode(IntEnum):
    """Controller modes as logged in ``run.npz`` (``mode``), ``summary.json`` and the viewer.

    ``BLEND`` is the linear blend from impact control into force control (Fig. 6.13).
    """

    POSITION = 0
    IMPACT = 1
    BLEND = 2
    FORCE = 3


class Command(NamedTuple):
    """A controller's output: a Cartesian force at the tool and extra joint torques.

    The loop applies τ = J_vᵀ ``force_world_N`` + ``tau_joint_Nm`` + g(q).
    """

    force_world_N: np.ndarray  # (3,) force the arm applies at the tool tip [N]
    tau_joint_Nm: np.ndarray  # (joints,) joint-space torques added to it [N·m or N]


class Controller(ABC):
    """One control law: the contract every law meets, shipped or a user's.

    A law declares, as class attributes:

    - ``law``: its name (``summary.json``, the recording, ``ddarm list``);
    - ``description``: one line;
    - ``Gains``: a frozen dataclass of its gains; a preset's or scenario's ``[gains]`` table is
      validated against it by pydantic (unknown keys, wrong types and ``__post_init__``'s
      range checks become errors naming the file and key). ``Gains()`` must be valid;
    - ``needs_arm``: whether it uses the controller's model of the arm (Pinocchio); it is
      then built with one (:class:`~ddarm.dynamics.ArmModel`, the run's, with its model error);
    - ``needs_loop_model`` (optional): whether it schedules its gains on the scenario's own
      sampled-data loop model (:class:`~ddarm.control.loop_model.LoopModel`); the run then
      hands it one through :meth:`bind_loop_model` when it is built, before the first tick;
    - ``telemetry`` (optional): names (with units) of internal signals the run records per
      tick, as the log's ``law_<name>`` columns, from :meth:`telemetry_values` after each
      ``compute`` (an estimate, a scheduled gain).

    Every law is built the same way, ``Law(gains, period_s, arm)``: ``gains`` an instance of
    ``Gains`` (``None``: the defaults), ``period_s`` the loop period [s], ``arm`` the model
    (``None`` for laws that do not need one). A law does not write a constructor: it builds
    its state in :meth:`setup`, from ``self.gains``, ``self.period_s`` and ``self.arm``.
    ``reset()`` clears its state; ``compute(obs, ref)`` runs once per tick and returns a
    :class:`Command`; ``mode`` is what it reports.
    """

    law: ClassVar[str]
    description: ClassVar[str] = ""
    #: whether the law can select its force along any unit direction (a reference's
    #: ``force_selection``, S = n nᵀ), not only along world axes (``force_axes``)
    selects_any_direction: ClassVar[bool] = False
    Gains: ClassVar[type[Any]]
    needs_arm: ClassVar[bool] = False
    needs_loop_model: ClassVar[bool] = False
    telemetry: ClassVar[tuple[str, ...]] = ()
    mode: Mode = Mode.POSITION
    gains: Any

    def __init__(
        self, gains: Any = None, period_s: float = 1 / 300, arm: ArmModel | None = None
    ) -> None:
        self.gains = gains if gains is not None else self.Gains()
        self.period_s = period_s
        if self.needs_arm and arm is None:
            arm = ArmModel()
        self.arm = arm
        self._prepare()
        self.setup()

    def _prepare(self) -> None:  # noqa: B027 - only families of laws need it
        """What a family of laws builds for all its members before their :meth:`setup` (the
        hybrid laws: the PD of the axes under position control)."""

    def setup(self) -> None:  # noqa: B027 - a law without state of its own keeps this no-op
        """Build the law's state from ``self.gains``, ``self.period_s`` and ``self.arm`` (set by
        the constructor, which every law shares and none overrides)."""

    def bind_loop_model(self, model: LoopModel) -> None:  # noqa: B027 - only some laws need it
        """Receive the loop model (a law with ``needs_loop_model``; the run calls it once)."""

    def reset(self) -> None:  # noqa: B027 - laws without state keep this no-op
        """Clear internal state (integrators, filters)."""

    @abstractmethod
    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        """The command for this tick."""

    @classmethod
    def check_scenario(cls, gains: Any, scenario: Any) -> list[tuple[str, str]]:
        """What this law needs of the scenario beyond its gains (a sensor, another law's
        absence), as (key, what is wrong) pairs; the scenario layer raises them when the
        scenario loads, an input error naming each key. None by default."""
        return []

    def position_axes(self, mode: Mode, force_axes: np.ndarray) -> np.ndarray:
        """(3,) bool: the world axes on which this law holds the tool to the reference position
        while it reports ``mode`` (``force_axes``, (3,): the reference's force-controlled
        axes): what ``max_tracking_error_m`` measures. By default every axis in position mode,
        and the axes other than the force axes in the others."""
        if mode == Mode.POSITION:
            return np.ones(3, bool)
        return np.asarray(force_axes) == 0

    def telemetry_values(self) -> Sequence[float]:
        """This tick's values of :attr:`telemetry`, in its order (called after ``compute``)."""
        return ()


def vector3(values: tuple[float, float, float], name: str, *, minimum: float = 0.0) -> None:
    """Validate a three-vector of gains: three finite numbers, each >= ``minimum``."""
    if len(values) != 3:
        raise ValueError(f"{name} needs 3 values (x, y, z), got {len(values)}")
    for v in values:
        if not np.isfinite(v) or v < minimum:
            raise ValueError(f"{name} values must be finite and >= {minimum}, got {list(values)}")
