"""The sampled-data loop model of a scenario (issue 14, part 1; a first step): the fourth-order
plant of eq. 2.32 along the force axis, driven by the controller as the simulated arm runs it.

- the actuator force held over each tick (zero-order hold at the loop rate), scaled by the
  plant's torque scale;
- the force sample taken inside a tick at the time the loop's own schedule takes it
  (:meth:`ddarm.sensing.SensorModel.force_schedule`, the sensor's rate and phase), held until
  the next one: the per-tick sample ages and their periodic pattern (3 ticks for 4 samples at
  300 / 400 Hz);
- the n-cycle velocity (x_k − x_{k−n}) / (n T) of the arm's axis;
- the law's integrator as the controller's own discrete filter (its (b, a), the ZOH of 1/s:
  T/(z − 1)), not a restatement.

The state per tick is the plant's (x_A, v_A, x_B, v_B), the held sample, the n past
positions and the integrator. Each tick's transition is exact (matrix exponentials, split at
the sample); over the pattern's period they compose into the monodromy matrix, whose spectral
radius decides stability. Poles are its eigenvalues' P-th roots z (P ticks in the pattern) and
s = ln z / T.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from ddarm.analysis.fourth_order import FourthOrderParams

#: The laws this model takes, and the gain it varies.
LAW_GAINS = {"proportional": "k_fp", "integral": "k_fi"}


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
    #: K_v on the true velocity instead of the n-cycle one (the delay budget's steps)
    exact_velocity: bool = False

    def budget(self, law: str) -> list[tuple[str, float | None]]:
        """The delay budget: the limit with the ZOH alone (a fresh sample at each tick, the
        true velocity, no torque deficit), then with the force sample's actual ages, then
        with the n-cycle velocity, then with the torque scale (the whole model)."""
        from dataclasses import replace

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

    def tick_matrix(self, law: str, gain: float, offset_s: float | None) -> np.ndarray:
        """One tick's transition of the augmented state [x_A, v_A, x_B, v_B, h, x_A(k−1) …
        x_A(k−n), I], for ``law`` at ``gain``, with the sample at ``offset_s`` into it."""
        n, T = self.velocity_cycles, self.period_s
        size = 4 + 1 + n + 1
        ih, ip, ii = 4, 5, 5 + n
        k2 = self.plant.k2
        C = np.array([k2, 0.0, -k2, 0.0])  # the sensor reads k2 (x_A − x_B)
        # the command: F = τ_s (−K_fp h − K_v (x_A − x_A(k−n)) / (n T) + K_fi I)
        F = np.zeros(size)
        if law == "proportional":
            F[ih] = -gain
        elif law == "integral":
            F[ii] = gain
        else:
            raise KeyError(law)
        if self.exact_velocity:  # the true v_A (for the delay budget)
            F[1] -= self.kv_Ns_per_m
        else:
            F[0] -= self.kv_Ns_per_m / (n * T)
            F[ip + n - 1] += self.kv_Ns_per_m / (n * T)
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
        # the integrator of the error −h, as the controller's filter: y = b0 u + z,
        # z' = (b1 − a1 b0) u − a1 z (its transposed direct form II, first order)
        b0, b1 = self.integrator_b
        a1 = self.integrator_a[1]
        if law == "integral":
            # I_k is the filter's output y_k = b0 u_k + z_k; with b0 = 0 (the ZOH of 1/s)
            # it is its state, and I_{k+1} = −a1 I_k + (b1 − a1 b0) u_k with u_k = −h_k
            if b0 != 0.0:
                raise ValueError("the integrator must have no direct term (b0 = 0)")
            A[ii, ii] = -a1
            A[ii, ih] = -(b1 - a1 * b0)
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
        hi = hi if hi is not None else (20.0 if law == "proportional" else 500.0)

        def margin(k: float) -> float:
            return self.spectral_radius(law, k) - 1.0

        # at gain 0 an integrator's pole sits on the unit circle: start just above it
        grid = np.linspace(hi / 400, hi, 400)
        prev = float(grid[0]) / 100
        if margin(prev) > 1e-12:
            return 0.0
        for k in grid:
            if margin(k) > 0:
                return float(brentq(margin, prev, k, xtol=1e-10))
            prev = float(k)
        return None


def sampled_loop(scenario: str, overrides: list[str] | None = None) -> SampledLoop:
    """The sampled-data loop of ``scenario``: its plant (``params_from_scenario``), its loop
    rate, its force sensor's schedule over one pattern, its velocity window on the axis, its
    torque scale, its law's K_v and integrator."""
    from math import gcd

    from ddarm import loop
    from ddarm.analysis.presets import params_from_scenario
    from ddarm.control.filters import DiscreteFilter
    from ddarm.scenario import load_scenario

    rs = load_scenario(scenario, overrides or [])
    sim = loop.build(rs)
    sc = rs.scenario
    params = params_from_scenario(scenario, overrides or [])
    m, lay = sim.plant.model, sim.plant.layout
    T = sim.period_s
    # the pattern: the ticks over which the sample times repeat (3 at 300 / 400 Hz)
    loop_hz, sensor_hz = round(sc.loop.rate_hz), round(sc.sensors.force_rate_hz)
    ticks = loop_hz // gcd(loop_hz, sensor_hz) if loop_hz == sc.loop.rate_hz else 1
    steps, _times = sim.sensors.force_schedule(ticks, T, sim.plant.dt_s)
    offsets = tuple(None if j < 0 else j * sim.plant.dt_s for j in steps)
    z_joint = lay.arm_dof.start + 2 if isinstance(lay.arm_dof, slice) else 2
    kv = getattr(rs.gains, "kv_Ns_per_m", 10.0)
    core = getattr(sim.controller, "core", None)  # an explicit force law's: its own filter
    integrator = getattr(core, "_integrator", None) or DiscreteFilter([1.0], [1.0, 0.0], T)
    return SampledLoop(
        plant=params,
        c1_plant_Ns_per_m=float(m.dof_damping[z_joint]),
        period_s=T,
        sample_offsets_s=offsets,
        velocity_cycles=int(sc.sensors.velocity_cycles[2]),
        torque_scale=1.0 if sc.plant.ideal else sc.plant.imperfections.torque_scale,
        kv_Ns_per_m=float(kv),
        integrator_b=tuple(float(v) for v in integrator.b),
        integrator_a=tuple(float(v) for v in integrator.a),
    )
