"""Hybrid force/position control: a force law on the selected world axes, Cartesian PD on the
others and joint PD on the wrist. Every explicit force and impedance law derives from this."""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar

import numba
import numpy as np

from ddarm.control.controller import Command, Controller, Mode, ReferenceSample
from ddarm.control.filters import DiscreteFilter, filter_step
from ddarm.control.position import PositionGains, PositionLaw, pd_law
from ddarm.sensing import Observation


@numba.njit(cache=True, inline="always")
def select_axes(
    mask: np.ndarray, f_pos: np.ndarray, f_force: np.ndarray, f_out: np.ndarray
) -> None:
    """f = (I − S) f_pos + S f_force with S = diag(mask) (3,), compiled."""
    for i in range(3):
        f_out[i] = (1.0 - mask[i]) * f_pos[i] + mask[i] * f_force[i]


@numba.njit(cache=True)
def select_projected(
    selection: np.ndarray, f_pos: np.ndarray, f_force: np.ndarray, f_out: np.ndarray
) -> None:
    """f = (I − S) f_pos + S f_force with S (3, 3) the projector n nᵀ onto a force direction
    off the world axes (Raibert and Craig's selection in a frame of the surface), compiled."""
    for i in range(3):
        f = f_pos[i]
        for j in range(3):
            f += selection[i, j] * (f_force[j] - f_pos[j])
        f_out[i] = f


@numba.njit(cache=True, inline="always")
def explicit_force(
    k_ff: float,
    k_fp: float,
    k_fi: float,
    kv_Ns_per_m: float,
    f_c: np.ndarray,
    f_m: np.ndarray,
    xd: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    z: np.ndarray,
    integral: np.ndarray,
    integral_limit: float,
    f_out: np.ndarray,
) -> None:
    """f = K_ff f_c + K_fp e + K_fi ∫e − K_v ẋ with e = f_c − f_m (3,), compiled.

    The integral steps only while K_fi ≠ 0, through the filter (b, a) with state ``z``
    (see :func:`~ddarm.control.filters.filter_step`), into ``integral`` (3,) in place; it and
    the filter's state are then held within ±``integral_limit`` (inf: no anti-windup).
    """
    e = np.empty(3)
    for i in range(3):
        e[i] = f_c[i] - f_m[i]
    if k_fi != 0.0:
        filter_step(b, a, z, e, integral)
        if integral_limit < np.inf:
            for i in range(3):
                integral[i] = min(max(integral[i], -integral_limit), integral_limit)
                for r in range(z.shape[0]):
                    z[r, i] = min(max(z[r, i], -integral_limit), integral_limit)
    for i in range(3):
        f = k_ff * f_c[i] + k_fp * e[i]
        if k_fi != 0.0:
            f += k_fi * integral[i]
        f_out[i] = f - kv_Ns_per_m * xd[i]


@numba.njit(cache=True)
def explicit_hybrid(
    pd_gains: np.ndarray,
    kw_qw_ref: np.ndarray,
    x_ref: np.ndarray,
    x: np.ndarray,
    xd_ref: np.ndarray,
    xd: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    mask: np.ndarray,
    force_N: float,
    n: np.ndarray,
    k_ff: float,
    k_fp: float,
    k_fi: float,
    kv_Ns_per_m: float,
    f_m: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    z: np.ndarray,
    integral: np.ndarray,
    integral_limit: float,
    f_out: np.ndarray,
    tau_out: np.ndarray,
) -> None:
    """One tick of an explicit force controller in one compiled call: the position PD
    (:func:`~ddarm.control.position.pd_law`), f_c = f_c n, the explicit force law
    (:func:`explicit_force`) and the axis selection (:func:`select_axes`), the same
    operations in the same order as the three calls (a test checks the bits)."""
    f_pos = np.empty(3)
    pd_law(pd_gains, kw_qw_ref, x_ref, x, xd_ref, xd, q, qd, f_pos, tau_out)
    f_c = np.empty(3)
    for i in range(3):
        f_c[i] = force_N * n[i]
    f_force = np.empty(3)
    explicit_force(
        k_ff, k_fp, k_fi, kv_Ns_per_m, f_c, f_m, xd, b, a, z, integral, integral_limit, f_force
    )
    select_axes(mask, f_pos, f_force, f_out)


@numba.njit(cache=True)
def explicit_projected(
    pd_gains: np.ndarray,
    kw_qw_ref: np.ndarray,
    x_ref: np.ndarray,
    x: np.ndarray,
    xd_ref: np.ndarray,
    xd: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    selection: np.ndarray,
    force_N: float,
    n: np.ndarray,
    k_ff: float,
    k_fp: float,
    k_fi: float,
    kv_Ns_per_m: float,
    f_m: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    z: np.ndarray,
    integral: np.ndarray,
    integral_limit: float,
    f_out: np.ndarray,
    tau_out: np.ndarray,
) -> None:
    """:func:`explicit_hybrid` along a direction n off the world axes, S = n nᵀ: the position
    PD, the explicit law on the error S (f_c − f_m) (so that its integral holds only the
    normal's error, whichever way friction pulls the measured force) and the projected
    selection (:func:`select_projected`), in one compiled call."""
    f_pos = np.empty(3)
    pd_law(pd_gains, kw_qw_ref, x_ref, x, xd_ref, xd, q, qd, f_pos, tau_out)
    f_c = np.empty(3)
    f_normal = np.empty(3)
    for i in range(3):
        f_c[i] = force_N * n[i]
        s = 0.0
        for j in range(3):
            s += selection[i, j] * f_m[j]
        f_normal[i] = s
    f_force = np.empty(3)
    explicit_force(
        k_ff, k_fp, k_fi, kv_Ns_per_m, f_c, f_normal, xd, b, a, z, integral, integral_limit,
        f_force,
    )  # fmt: skip
    select_projected(selection, f_pos, f_force, f_out)


class HybridController(Controller):
    """f = (I − S) f_pos + S f_force, with S = diag(selected axes) from the reference.

    The base of a force law: subclasses implement :meth:`force_command`, the force law along
    the selected axes, given the commanded force vector f_c = f_c n [N] (n the reference
    direction). Their ``Gains`` carry a ``position: PositionGains`` field, the Cartesian PD
    of the other axes and the wrist's joint PD.
    """

    mode = Mode.FORCE
    #: the selection may be any direction (a reference's ``force_selection``), not only
    #: world axes; a law whose own force law reads ``force_axes`` says False
    selects_any_direction: ClassVar[bool] = True

    def _prepare(self) -> None:
        position = getattr(self.gains, "position", None)
        if not isinstance(position, PositionGains):
            raise TypeError(
                f"{type(self).__name__}.Gains needs a field 'position: PositionGains' "
                "(the PD of the axes that are not force-controlled)"
            )
        self._position = PositionLaw(position)

    def position_axes(self, mode: Mode, force_axes: np.ndarray) -> np.ndarray:
        # the axes off the force direction, where the PD has a stiffness
        return (np.asarray(force_axes) == 0) & (np.asarray(self.gains.position.kp_N_per_m) > 0)

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        f_pos, tau = self._position(obs, ref)
        f_c = ref.force_N * ref.force_direction_world
        f = np.empty(3)
        f_force = self.force_command(obs, ref, f_c)
        if getattr(f_force, "shape", None) != (3,):  # the compiled selection reads 3 values
            got = getattr(f_force, "shape", type(f_force).__name__)
            raise ValueError(
                f"{type(self).__name__}.force_command must return an array of shape (3,), got {got}"
            )
        if ref.force_selection is None:
            select_axes(ref.force_axes, f_pos, f_force, f)
        else:
            select_projected(ref.force_selection, f_pos, f_force, f)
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
        #: the integral's filter (its coefficients and state: the compiled tick's operands)
        self.integrator = DiscreteFilter([1.0], [1.0, 0.0], period_s)
        self.integral = np.zeros(3)  # ∫(f_c − f_m) dt [N·s], updated in place

    def reset(self) -> None:
        self.integrator.reset()
        self.integral[:] = 0.0

    def retune_integral(self, k_fi: float) -> None:
        """Act with ``k_fi`` from the next tick on, bumplessly: the integral (and its filter's
        state) rescaled by old / new so that the term K_fi ∫e, the force it commands, does not
        jump (a gain scheduler's change; the supervisor's blend keeps ∫e instead)."""
        if k_fi <= 0.0:
            raise ValueError(f"k_fi must be > 0, got {k_fi}")
        if self.k_fi != 0.0:
            ratio = self.k_fi / k_fi
            self.integral *= ratio
            self.integrator.state[:] *= ratio
        self.k_fi = k_fi

    def integral_limit(self) -> float:
        """The anti-windup bound on ∫e at the present K_fi [N·s] (inf: none)."""
        k_fi = self.k_fi
        if self.anti_windup_N is not None and k_fi != 0.0:
            return self.anti_windup_N / abs(k_fi)
        return np.inf

    def __call__(self, f_c: np.ndarray, f_m: np.ndarray, xd: np.ndarray) -> np.ndarray:
        k_fi = self.k_fi
        lim = self.integral_limit()
        f, integ = np.empty(3), self.integrator
        explicit_force(
            self.k_ff, self.k_fp, k_fi, self.kv, f_c, f_m, xd, integ.b, integ.a, integ.state,
            self.integral, lim, f,
        )  # fmt: skip
        return f


class ExplicitForceController(HybridController):
    """A hybrid controller whose force law is an :class:`ExplicitForceLaw` (P, I, PI).

    Its gains (K_ff, K_fp, K_fi) can be blended: :meth:`force_gains` and
    :meth:`set_force_gains` are the interface the supervisor's blend (Fig. 6.13) uses.
    """

    core: ExplicitForceLaw

    def reset(self) -> None:
        self.core.reset()

    def force_gains(self) -> tuple[float, float, float]:
        """The explicit force law's (K_ff, K_fp, K_fi) as they act now."""
        c = self.core
        return c.k_ff, c.k_fp, c.k_fi

    def set_force_gains(self, k_ff: float, k_fp: float, k_fi: float) -> None:
        """Act with (K_ff, K_fp, K_fi) from the next tick on (the integral keeps its state)."""
        c = self.core
        c.k_ff, c.k_fp, c.k_fi = k_ff, k_fp, k_fi

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        return self.core(f_c, obs.f_world_N, obs.xd_tool_world_m_s)

    def kernel_operands(
        self, ref: ReferenceSample, n_joints: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What :func:`explicit_hybrid` takes of the law, for a tick compiled whole
        (:mod:`ddarm.run.compiled_tick`): the PD's gain block and K_w q_w,d at ``ref``'s wrist,
        the force gains as they act now (K_ff, K_fp, K_fi, K_v, the integral's bound), and the
        integrator's b, a, state and ∫e, the last two updated in place by the kernel."""
        gains, kw_qw = self._position.operands(ref, n_joints)
        c = self.core
        integ = c.integrator
        force = np.array([c.k_ff, c.k_fp, c.k_fi, c.kv, c.integral_limit()])
        return gains, kw_qw, force, integ.b, integ.a, integ.state, c.integral

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        """:meth:`HybridController.compute` with :meth:`force_command`, in one compiled call
        (:func:`explicit_hybrid`)."""
        if ref.force_selection is not None:  # a direction off the world axes: S = n nᵀ
            return self._compute_projected(obs, ref, ref.force_selection)
        n = len(obs.q)
        gains, kw_qw = self._position.operands(ref, n)
        c = self.core
        integ = c.integrator
        f, tau = np.empty(3), np.empty(n)
        explicit_hybrid(
            gains, kw_qw, ref.x_world_m, obs.x_tool_world_m, ref.xd_world_m_s,
            obs.xd_tool_world_m_s, obs.q, obs.qd, ref.force_axes, ref.force_N,
            ref.force_direction_world, c.k_ff, c.k_fp, c.k_fi, c.kv, obs.f_world_N, integ.b,
            integ.a, integ.state, c.integral, c.integral_limit(), f, tau,
        )  # fmt: skip
        return Command(f, tau)

    def _compute_projected(
        self, obs: Observation, ref: ReferenceSample, selection: np.ndarray
    ) -> Command:
        """The tick along a direction n off the world axes (:func:`explicit_projected`)."""
        n = len(obs.q)
        gains, kw_qw = self._position.operands(ref, n)
        c = self.core
        integ = c.integrator
        f, tau = np.empty(3), np.empty(n)
        explicit_projected(
            gains, kw_qw, ref.x_world_m, obs.x_tool_world_m, ref.xd_world_m_s,
            obs.xd_tool_world_m_s, obs.q, obs.qd, selection, ref.force_N,
            ref.force_direction_world, c.k_ff, c.k_fp, c.k_fi, c.kv, obs.f_world_N, integ.b,
            integ.a, integ.state, c.integral, c.integral_limit(), f, tau,
        )  # fmt: skip
        return Command(f, tau)
