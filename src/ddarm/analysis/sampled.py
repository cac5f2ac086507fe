"""The sampled-data loop model of a scenario (issue 14, part 1; a first step): the fourth-order
plant of eq. 2.32 along the force axis, driven by the controller as the simulated arm runs it.

- the actuator force held over each tick (zero-order hold at the loop rate), scaled by the
  plant's torque scale;
- the force sample taken inside a tick at the time the loop's own schedule takes it
  (:meth:`ddarm.sensing.SensorModel.force_schedule`, the sensor's rate and phase), held until
  the next one: the per-tick sample ages and their periodic pattern (3 ticks for 4 samples at
  300 / 400 Hz);
- the n-cycle velocity (x_k − x_{k−n}) / (n T) of the arm's axis, at the sensors' own gain;
- the law's tick read off its controller's compiled kernel (:func:`probe_law` runs
  :func:`ddarm.control.hybrid.explicit_force` on unit inputs): K_fp, K_v and the integrator as
  the controller's own discrete filter (its (b, a), the ZOH of 1/s: T/(z − 1)), not a
  restatement.

The state per tick is the plant's (x_A, v_A, x_B, v_B), the held sample, the n past
positions and the integrator. Each tick's transition is exact (matrix exponentials, split at
the sample); over the pattern's period they compose into the monodromy matrix, whose spectral
radius decides stability. Poles are its eigenvalues' P-th roots z (P ticks in the pattern) and
s = ln z / T.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from ddarm.analysis.fourth_order import FourthOrderParams
from ddarm.core.moved import moved_names

#: The laws this model takes, and the gain it varies (PD's K_fd and filter pole are the
#: loop's own, :attr:`SampledLoop.k_fd_s` and :attr:`SampledLoop.filter_a_rad_s`).
LAW_GAINS = {"proportional": "k_fp", "integral": "k_fi", "pd": "k_fp", "pd_filtered": "k_fp"}


@dataclass(frozen=True)
class DiscreteLaw:
    """One tick of an explicit force law along one axis, as the linear map its controller's
    compiled kernel computes (:func:`ddarm.control.hybrid.explicit_force`, probed, not
    restated): the command ``F = meas h + vel v + out · z`` from the held force sample h, the
    velocity estimate v and the integrator filter's state z, which steps as
    ``z' = state z + inp h``."""

    meas: float
    vel: float
    out: np.ndarray  # (r,)
    state: np.ndarray  # (r, r)
    inp: np.ndarray  # (r,)


def probe_law(
    k_fp: float, k_fi: float, kv_Ns_per_m: float, b: tuple[float, ...], a: tuple[float, ...]
) -> DiscreteLaw:
    """The :class:`DiscreteLaw` of the controller's kernel at these gains and integrator
    filter (b, a): the kernel is run on unit inputs (the law is linear in them), so the model
    discretizes the law exactly as the controller does. Without K_fi the kernel never steps
    its integrator, which then has no state in the loop (r = 0)."""
    from ddarm.control.hybrid import explicit_force  # lazy: defers mujoco, numba, pinocchio

    bb, aa = np.asarray(b, dtype=float), np.asarray(a, dtype=float)
    r = max(len(aa) - 1, 1)

    def run(f_m: float, xd: float, z0: np.ndarray) -> tuple[float, np.ndarray]:
        z = np.zeros((r, 3))
        z[:, 0] = z0
        f_out = np.empty(3)
        zero = np.zeros(3)
        explicit_force(0.0, k_fp, k_fi, kv_Ns_per_m, zero, np.array([f_m, 0.0, 0.0]),
                       np.array([xd, 0.0, 0.0]), bb, aa, z, np.zeros(3), np.inf, f_out)  # fmt: skip
        return float(f_out[0]), z[:, 0].copy()

    none = np.zeros(r)
    meas, inp = run(1.0, 0.0, none)
    vel, _ = run(0.0, 1.0, none)
    if k_fi == 0.0:
        return DiscreteLaw(meas, vel, np.zeros(0), np.zeros((0, 0)), np.zeros(0))
    cols = [run(0.0, 0.0, np.eye(r)[j]) for j in range(r)]
    return DiscreteLaw(
        meas, vel, np.array([c for c, _ in cols]), np.column_stack([z for _, z in cols]), inp
    )


def probe_pd(law: str, k_fp: float, k_fd_s: float, kv_Ns_per_m: float, filter_a_rad_s: float,
             period_s: float) -> DiscreteLaw:  # fmt: skip
    """The :class:`DiscreteLaw` of a PD law's tick, read off its controller's own
    ``force_command`` run on unit inputs: ``pd`` (:class:`ddarm.control.pd.PDForceController`),
    whose state is last tick's error, or ``pd_filtered``
    (:class:`ddarm.control.pd_filtered.PDFilteredForceController`), whose state is its
    feedback filter's. The reference is held (its derivative is 0 in the loop)."""
    from ddarm.control.pd import PDForceController, PDGains  # lazy: defers mujoco, numba, pinocchio

    # lazy: defers mujoco, numba, pinocchio
    from ddarm.control.pd_filtered import PDFilteredForceController, PDFilteredGains
    from ddarm.sensing import Observation  # lazy: defers mujoco, numba, pinocchio

    zero = np.zeros(3)

    def unchecked(gains: Any, **values: float) -> Any:
        """``gains`` with ``values`` set past its range checks: the model may ask what a gain
        the law refuses to run would do (an analysis' grid, a limit's search)."""
        for key, value in values.items():
            object.__setattr__(gains, key, float(value))
        return gains

    if law == "pd":
        gains_pd = unchecked(PDGains(), k_fp=k_fp, k_fd=k_fd_s, kv_Ns_per_m=kv_Ns_per_m)
        pd = PDForceController(gains_pd, period_s)

        def put(z: float) -> None:
            pd.previous_error_N = np.array([z, 0.0, 0.0])

        def get() -> float:
            e = pd.previous_error_N
            return 0.0 if e is None else float(e[0])

        ctrl: PDForceController | PDFilteredForceController = pd
    elif law == "pd_filtered":
        gains = unchecked(PDFilteredGains(), k_fp=k_fp, k_fd=k_fd_s,
                          filter_a_rad_s=filter_a_rad_s, kv_Ns_per_m=kv_Ns_per_m)  # fmt: skip
        pdf = PDFilteredForceController(gains, period_s)
        if pdf.feedback_filter.order != 1:
            raise ValueError("the feedback filter a/(s + a) has one state")

        def put(z: float) -> None:
            pdf.feedback_filter.state[0, 0] = z

        def get() -> float:
            return float(pdf.feedback_filter.state[0, 0])

        ctrl = pdf
    else:
        raise KeyError(law)

    def run(f_m: float, xd: float, z0: float) -> tuple[float, float]:
        ctrl.reset()
        put(z0)
        obs = Observation(0.0, np.zeros(6), np.zeros(6), zero, np.array([xd, 0.0, 0.0]),
                          np.array([f_m, 0.0, 0.0]), 0.0, None)  # type: ignore[arg-type]  # fmt: skip
        f = ctrl.force_command(obs, None, zero)  # type: ignore[arg-type]
        return float(f[0]), get()

    meas, inp = run(1.0, 0.0, 0.0)
    vel, _ = run(0.0, 1.0, 0.0)
    out, state = run(0.0, 0.0, 1.0)
    return DiscreteLaw(meas, vel, np.array([out]), np.array([[state]]), np.array([inp]))


@dataclass(frozen=True)
class SampledLoop:
    """The loop's fixed parts: the plant (its own joint damping ``c1_plant``, not K_v), the
    loop period, the sample offsets within each tick of the pattern (None: no sample), the
    velocity window, the torque scale, K_v, and the integrator's first-order filter (b, a)."""

    plant: FourthOrderParams
    c1_plant_Ns_per_m: float
    period_s: float
    sample_offsets_s: tuple[float | None, ...]
    velocity_cycles: int
    torque_scale: float
    kv_Ns_per_m: float
    integrator_b: tuple[float, ...]
    integrator_a: tuple[float, ...]
    #: the velocity estimate's gain on x_k − x_{k−n}: the sensors' own 1 / (n T) [1/s]
    velocity_gain_per_s: float
    #: K_v on the true velocity instead of the n-cycle one (the delay budget's steps)
    exact_velocity: bool = False
    #: the PD laws' derivative gain [s] and ``pd_filtered``'s filter pole [rad/s]
    k_fd_s: float = 0.0
    filter_a_rad_s: float = 10.0

    def budget(self, law: str) -> list[tuple[str, float | None]]:
        """The delay budget: the limit with the ZOH alone (a fresh sample at each tick, the
        true velocity, no torque deficit), then with the force sample's actual ages, then
        with the n-cycle velocity, then with the torque scale (the whole model)."""

        steps = [
            ("ZOH alone", replace(self, sample_offsets_s=(self.period_s,) * len(
                self.sample_offsets_s), exact_velocity=True, torque_scale=1.0)),
            ("+ the force sample's age", replace(self, exact_velocity=True, torque_scale=1.0)),
            (f"+ the {self.velocity_cycles}-cycle velocity", replace(self, torque_scale=1.0)),
            (f"+ the torque scale {self.torque_scale:g}", self),
        ]  # fmt: skip
        return [(name, m.stability_limit_gain(law)) for name, m in steps]

    def _continuous(self) -> tuple[np.ndarray, np.ndarray]:
        p = self.plant
        A = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-p.k2 / p.mA, -(p.c2 + self.c1_plant_Ns_per_m) / p.mA, p.k2 / p.mA, p.c2 / p.mA],
                [0.0, 0.0, 0.0, 1.0],
                [p.k2 / p.mB, p.c2 / p.mB, -(p.k2 + p.k3) / p.mB, -(p.c2 + p.c3) / p.mB],
            ]
        )
        B = np.array([0.0, 1.0 / p.mA, 0.0, 0.0])
        return A, B

    def _hold(self, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """Φ(τ), Γ(τ): the plant over τ under a held force (one matrix exponential)."""
        A, B = self._continuous()
        M = np.zeros((5, 5))
        M[:4, :4], M[:4, 4] = A * tau, B * tau
        E = expm(M)
        return E[:4, :4], E[:4, 4]

    def law(self, law: str, gain: float) -> DiscreteLaw:
        """The law's tick at ``gain`` (K_fp for P and PD, K_fi for I, the other 0), from its
        controller's kernel (:func:`probe_law`, :func:`probe_pd`)."""
        if law not in LAW_GAINS:
            raise KeyError(law)
        if law in ("pd", "pd_filtered"):
            return probe_pd(law, gain, self.k_fd_s, self.kv_Ns_per_m, self.filter_a_rad_s,
                            self.period_s)  # fmt: skip
        k_fp, k_fi = (gain, 0.0) if law == "proportional" else (0.0, gain)
        return probe_law(k_fp, k_fi, self.kv_Ns_per_m, self.integrator_b, self.integrator_a)

    def tick_matrix(self, law: str, gain: float, offset_s: float | None) -> np.ndarray:
        """One tick's transition of the augmented state [x_A, v_A, x_B, v_B, h, x_A(k−1) …
        x_A(k−n), z], for ``law`` at ``gain``, with the sample at ``offset_s`` into it."""
        d = self.law(law, gain)
        n, T = self.velocity_cycles, self.period_s
        r = len(d.out)
        size = 4 + 1 + n + r
        ih, ip, iz = 4, 5, 5 + n
        k2 = self.plant.k2
        C = np.array([k2, 0.0, -k2, 0.0])  # the sensor reads k2 (x_A − x_B)
        # the command F = τ_s (meas h + vel v + out · z), v the sensors' n-cycle velocity
        F = np.zeros(size)
        F[ih] = d.meas
        F[iz:] = d.out
        if self.exact_velocity:  # the true v_A (for the delay budget)
            F[1] += d.vel
        else:
            F[0] += d.vel * self.velocity_gain_per_s
            F[ip + n - 1] -= d.vel * self.velocity_gain_per_s
        F *= self.torque_scale
        Phi, Gam = self._hold(T)
        A = np.zeros((size, size))
        A[:4, :4] = Phi
        A[:4, :] += np.outer(Gam, F)
        if offset_s is None:
            A[ih, ih] = 1.0
        else:
            P1, G1 = self._hold(offset_s)
            A[ih, :4] = C @ P1
            A[ih, :] += (C @ G1) * F
        A[ip, 0] = 1.0  # x_A(k) becomes the newest past position
        for j in range(1, n):
            A[ip + j, ip + j - 1] = 1.0
        A[iz:, iz:] = d.state  # the integrator steps on this tick's held sample
        A[iz:, ih] = d.inp
        return A

    def monodromy(self, law: str, gain: float) -> np.ndarray:
        """The transition over the sample pattern's period (the ticks' product)."""
        M = None
        for offset in self.sample_offsets_s:
            A = self.tick_matrix(law, gain, offset)
            M = A if M is None else A @ M
        assert M is not None
        return M

    def spectral_radius(self, law: str, gain: float) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.monodromy(law, gain)))))

    def poles(self, law: str, gain: float) -> tuple[np.ndarray, np.ndarray]:
        """The closed loop's poles per tick: z (the monodromy's eigenvalues' P-th roots) and
        s = ln z / T [1/s]. Multipliers at 0 (the velocity window's and the held sample's
        pure delays, which leave the loop in a finite number of ticks) have no s and are left
        out."""
        mu = np.linalg.eigvals(self.monodromy(law, gain))
        mu = mu[np.abs(mu) > 1e-12 * max(1.0, float(np.max(np.abs(mu))))]
        P = len(self.sample_offsets_s)
        z = np.exp(np.log(mu.astype(complex)) / P)
        return z, np.log(z) / self.period_s

    def stability_limit_gain(self, law: str, hi: float | None = None) -> float | None:
        """The smallest positive gain at which the spectral radius reaches 1 (brentq); None
        if it stays below up to ``hi``."""
        hi = hi if hi is not None else (500.0 if law == "integral" else 20.0)

        def margin(k: float) -> float:
            return self.spectral_radius(law, k) - 1.0

        # start just above 0 (at exactly K_fi = 0 the integrator has no state in the loop)
        grid = np.linspace(hi / 400, hi, 400)
        prev = float(grid[0]) / 100
        if margin(prev) > 1e-12:
            return 0.0
        for k in grid:
            if margin(k) > 0:
                return float(brentq(margin, prev, k, xtol=1e-10))
            prev = float(k)
        return None


def ring_of(model: SampledLoop, law: str = "proportional", gain: float = 0.0) -> complex:
    """The loop's ring: its least-damped oscillatory pole s [1/s] (by default a tap test's
    law: the open-loop force law, K_fp = 0, its K_v); nan if it has none."""
    _, s = model.poles(law, gain)
    s = s[s.imag > 1.0]
    if not len(s):
        return complex("nan")
    return complex(s[np.argmax(s.real)])


def stiffness_schedule(
    model: SampledLoop, law: str, stiffnesses_N_per_m: tuple[float, ...]
) -> tuple[float | None, ...]:
    """The stability limit of ``law``'s gain on each surface stiffness k3 [N/m], the rest of
    ``model`` unchanged: what a law that schedules its gain on an identified stiffness reads
    (:class:`ddarm.control.adaptive.AdaptiveIntegralController`). Cached on the
    model without its k3: runs of one plant in a process share it, whatever their surface."""

    return _schedule(replace(model, plant=replace(model.plant, k3=0.0)), law, stiffnesses_N_per_m)


@lru_cache(maxsize=64)
def _schedule(
    model: SampledLoop, law: str, stiffnesses_N_per_m: tuple[float, ...]
) -> tuple[float | None, ...]:
    return tuple(
        replace(model, plant=replace(model.plant, k3=float(k))).stability_limit_gain(law)
        for k in stiffnesses_N_per_m
    )


# the sampled loop of a scenario, or of a built simulation, is the run layer's now
__getattr__ = moved_names(
    "ddarm.analysis.sampled",
    {"sampled_loop": "ddarm.run.models", "loop_model": "ddarm.run.loop_model"},
)
