"""Motion through free space under artificial potentials (thesis §7.6.1, §7.7): the tool is
pushed by f = −∇U(x) − D ẋ of a field of superquadric obstacles and a well around the goal."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import field
from typing import Annotated, Any, Protocol

import numpy as np
from pydantic import Field

from ddarm.control.controller import Command, Controller, Mode, ReferenceSample, vector3
from ddarm.control.gains import check_positive, gains
from ddarm.control.position import PositionGains, PositionLaw
from ddarm.potentials import compiled
from ddarm.potentials.energies import WELLS, ConicalWell, make_well
from ddarm.potentials.moving import MovingObstacle
from ddarm.potentials.spec import MAX_OBSTACLES, ObstacleSpec, build_field, build_obstacle
from ddarm.sensing import Observation


class ObstacleCentres(Protocol):
    """Where a sensor reports the law's moving obstacles (§8.3: visual feedback of object
    position): :meth:`centres_at` gives each one's centre (d,) [m] at a tick's time, in the
    order of the law's ``moving`` list. The run layer's camera and estimator are one
    (:mod:`ddarm.run.perception`)."""

    def centres_at(self, t_s: float) -> Sequence[np.ndarray]: ...


@gains
class PotentialFieldGains:
    """A conical (or quadratic) well (eqs. 7.8, 7.4), obstacles (the potentials' one
    :class:`~ddarm.potentials.spec.ObstacleSpec`, also the planar arms'; one with a ``motion``
    moves, and the field follows it every tick), and damping. The
    well's centre is ``goal_world_m`` where given, else the reference position; ``well =
    "none"`` is teleoperation: the damping then tracks the reference velocity (the operator's
    command), f = D (ẋ_ref − ẋ) − ∇U_obstacles in x and y, with z held at the reference by the
    position gains."""

    well: str = "conical"
    goal_world_m: tuple[float, float, float] | None = None
    well_k_N_per_m: float = 150.0
    well_s_m: float = 0.1
    damping_Ns_per_m: tuple[float, float, float] = (150.0, 150.0, 150.0)
    max_force_N: float = 60.0
    #: at most MAX_OBSTACLES (ddarm.potentials.spec)
    obstacles: Annotated[tuple[ObstacleSpec, ...], Field(max_length=MAX_OBSTACLES)] = ()
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        if self.well not in WELLS:
            raise ValueError(f"well must be one of {', '.join(WELLS)}, got {self.well!r}")
        check_positive("well_k_N_per_m", self.well_k_N_per_m, 1e5)
        check_positive("well_s_m", self.well_s_m, 10.0)
        vector3(self.damping_Ns_per_m, "damping_Ns_per_m")
        check_positive("max_force_N", self.max_force_N, 1e4)


class PotentialFieldController(Controller):
    """f = −∇U(x) − D ẋ [N], U = U_well(x − x_ref) + Σ U_obstacle(K(x)) (eqs. 7.8, 7.31, 7.32),
    limited to ``max_force_N``; τ = J_vᵀ f + τ_wrist + g, the wrist held in joint space.

    The well's centre is the scenario's reference position, so a path moves the goal. The
    thesis' DD Arm II experiments used a conical well k = 150 N/m, s = 0.1 m and damping
    150 N·s/m (§7.7).

    A moving obstacle is placed at its true centre at the tick's time, or, once
    :meth:`perceive` has given the law a sensor (a camera, ``[perception]``), where that sensor
    reports it: the law then never asks its obstacles where they are.
    """

    law = "potential_field"
    description = "artificial potentials: a well at the reference plus superquadric obstacles"
    mode = Mode.POSITION
    Gains = PotentialFieldGains
    gains: PotentialFieldGains
    #: the tick in one compiled call where it can be (a well, superquadric metrics); False
    #: takes the numpy path, which the compiled call reproduces term by term
    fused = True

    def setup(self) -> None:
        g = self.gains
        self._position = PositionLaw(g.position)

        fixed = [o for o in g.obstacles if o.motion is None]
        self.field = build_field([o for o in fixed if not o.planar])
        self.field_xy = build_field([o for o in fixed if o.planar])
        # obstacles that move (§8.3): placed at the tick's time, every tick
        self.moving = [
            (MovingObstacle(build_obstacle(o), o.motion), 2 if o.planar else 3)
            for o in g.obstacles
            if o.motion is not None
        ]
        # the well about the origin, taken at the tool's offset from the (moving) goal
        self.well = make_well(g.well, (0.0, 0.0, 0.0), g.well_k_N_per_m, g.well_s_m)
        self._damping = np.array(g.damping_Ns_per_m)
        self._goal = None if g.goal_world_m is None else np.array(g.goal_world_m)
        # each obstacle's K at the tick before: the compiled evaluator starts from it
        self._warm = [np.full(1, -1.0) for _ in self.field.obstacles]
        self._warm_xy = [np.full(1, -1.0) for _ in self.field_xy.obstacles]
        self._warm_moving = [np.full(1, -1.0) for _ in self.moving]
        # the tick's obstacles, flat: (obstacle, its K, the coordinates it acts on)
        self._fixed = [
            *zip(self.field.obstacles, self._warm, [3] * len(self._warm), strict=True),
            *zip(self.field_xy.obstacles, self._warm_xy, [2] * len(self._warm_xy), strict=True),
        ]
        self._max_force2 = g.max_force_N**2
        self._perceived: ObstacleCentres | None = None
        # the tick in one compiled call (well, damping, obstacles, limit) where every obstacle
        # has the superquadric metric; moving ones get their centre written in each tick
        every = [ob for ob, _, _ in self._fixed] + [m.obstacle for m, _ in self.moving]
        self._fused = (
            self.fused and self.well is not None and all(o.metric == "superquadric" for o in every)
        )
        if self._fused:
            # (shape, α, β, and the energy's three: the last of its point arguments)
            rows = [
                (o._params, o.alpha, o.beta, o._point_args[-3], o._point_args[-2],
                 o._point_args[-1])
                for o in every
            ]  # fmt: skip
            self._F, self._I = compiled.pack(rows)
            self._fused_warm = np.full(len(every), -1.0)
            self._moving_rows = [
                (len(self._fixed) + i, mob, d) for i, (mob, d) in enumerate(self.moving)
            ]
            conical = isinstance(self.well, ConicalWell)
            self._well_args = (
                compiled.WELL_CONICAL if conical else compiled.WELL_QUADRATIC,
                g.well_k_N_per_m,
                g.well_s_m,
                g.max_force_N,
            )

    def perceive(self, centres: ObstacleCentres | None) -> None:
        """Read the moving obstacles' centres from ``centres`` (None: their true motion)."""
        self._perceived = centres

    def kernel_operands(self, ref: ReferenceSample, n_joints: int) -> tuple[Any, ...] | None:
        """What the compiled call of :meth:`compute` takes of the law, for a tick compiled
        whole (:mod:`ddarm.run.compiled_tick`), or None where the law takes the numpy path or
        has obstacles that move: the PD's gain block and K_w q_w,d at ``ref``'s wrist (the
        wrist's torques), the damping, the fixed goal (NaN: the reference position), the
        well's (kind, k, s, force limit), and the packed obstacles with their warm K."""
        if not self._fused or self._moving_rows:
            return None
        gains, kw_qw = self._position.operands(ref, n_joints)
        goal = np.full(3, np.nan) if self._goal is None else self._goal
        well = self._well_args
        return gains, kw_qw, self._damping, goal, well, self._F, self._I, self._fused_warm

    def position_axes(self, mode: Mode, force_axes: np.ndarray) -> np.ndarray:
        # the well pulls to the goal and the obstacles push: no axis follows the path, but z
        # when teleoperated (the horizontal plane held by the PD)
        return np.array([False, False, self.well is None])

    def reset(self) -> None:
        super().reset()
        for K in (*self._warm, *self._warm_xy, *self._warm_moving):
            K[:] = -1.0
        if self._fused:
            self._fused_warm[:] = -1.0

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        x = obs.x_tool_world_m
        f_pos, tau = self._position(obs, ref)  # the PD force, and the wrist's torques
        seen = None if self._perceived is None else self._perceived.centres_at(ref.t_s)
        if self._fused:
            goal = ref.x_world_m if self._goal is None else self._goal
            if seen is None:
                for row, mob, d in self._moving_rows:
                    self._F[row, :d] = mob.centre_at(ref.t_s)
            else:
                for (row, _, d), centre in zip(self._moving_rows, seen, strict=True):
                    self._F[row, :d] = centre
            f = np.empty(3)
            compiled.potential_field_force(
                x, obs.xd_tool_world_m_s, goal, self._damping, *self._well_args,
                self._F, self._I, self._fused_warm, f,
            )  # fmt: skip
            return Command(f, tau)
        if self.well is None:  # teleoperated
            f = self._damping * (obs.xd_tool_world_m_s - ref.xd_world_m_s)  # −f for now
            f[2] = -f_pos[2]  # the horizontal plane is held: z follows the reference by PD
        else:
            goal = ref.x_world_m if self._goal is None else self._goal
            f = self._damping * obs.xd_tool_world_m_s  # −f, summed then negated once
            f += self.well.gradient_at_offset(x - goal)
        for ob, K, d in self._fixed:
            if d == 3:
                f += ob.gradient_at(x, K)
            else:
                f[:2] += ob.gradient_at(x[:2], K)
        if seen is None:
            for (mob, d), K in zip(self.moving, self._warm_moving, strict=True):
                f[:d] += mob.gradient_at(x[:d], ref.t_s, K)
        else:
            for (mob, d), K, centre in zip(self.moving, self._warm_moving, seen, strict=True):
                f[:d] += mob.gradient_at_centre(x[:d], centre, K)
        np.negative(f, out=f)
        norm2 = float(f @ f)
        if norm2 > self._max_force2:
            f *= self.gains.max_force_N / math.sqrt(norm2)
        return Command(f, tau)
