"""Online identification of the environment in contact (§8.3's first item): recursive least
squares on the spring-damper of eq. 2.1,

    f = k_e (p − p_0) + c_e ṗ,

with p the contact point's penetration along the force direction [m], ṗ its rate [m/s], f
the measured force [N] and p_0 the surface's rest point. In three stages:

1. **the rest point**, from the first ``rest_samples`` samples of a contact, once the force
   has risen by ``rest_min_rise_N`` over them (the approach's rise is what excites it; a
   contact that begins in a hold keeps stage 1 going until it moves): least squares on
   f = k (p − p_ref) + f_0, p_ref where contact began, gives p_0 = p_ref − f_0 / k. The
   damping is left out here: on a ramp in force ṗ is nearly constant, and its term would
   trade off against f_0 (a 100 N·s/m error at 3 mm/s moves p_0 by 23 µm on 13 000 N/m,
   10 % of the penetration on 100 000);
2. **k_e** from then on, with p_0 held: recursive least squares with exponential forgetting
   λ (memory about 1 / (1 − λ) samples) on the ratio f / (p − p_0), so that a surface whose
   stiffness changes is followed. On the ratio every sample weighs the same relative error:
   fitted through the origin instead, the deep samples of a soft surface would outweigh the
   shallow ones of the same surface stiffened (by (1.5 / 0.2)² ≈ 60 between 13 000 and
   100 000 N/m at 20 N) and hold the estimate back for seconds. A hold identifies k_e from
   its level alone;
3. **c_e** from what k_e leaves, f − k_e (p − p_0) = c_e ṗ, by its own recursive least
   squares, only on samples that move (|ṗ| above ``damping_min_speed_m_s``) while k_e is
   settled (two of its memories into stage 2, within 5 % of itself a memory ago, and the
   sample's ratio within three standard deviations of it: a converging or changing k_e
   lags, and its lag would read as a damping). A hold has no
   motion to show a damping: c_e stays unidentified (NaN, its standard error infinite)
   until something moves. Fitted
   jointly with k_e, c_e would take up the lag of k_e whenever the surface drifts under a
   held force (its motion then correlates with the change) and spoil both.

The confidence measure is each parameter's standard error: its covariance scaled by its
residuals' (exponentially weighted) variance; for k_e, relative to k_e. It is the textbook
estimate for white residuals, where it overstates the spread of the exponentially weighted
mean by √(1 + λ) ≈ 1.4; residuals correlated over several samples (a contact's ring) have
fewer independent samples than it counts, and it then understates the spread.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The regressors' scales: penetration in millimetres, its rate in centimetres per second.
P_SCALE_M, V_SCALE_M_S = 1e-3, 1e-2
#: Stage 2 skips samples shallower than this [mm] (the ratio f / (p − p_0) is noise there).
MIN_PENETRATION_MM = 0.01
#: k_e counts as steady when it moved less than this fraction over its last memory: only then
#: is c_e fitted (a changing surface's lagging k_e would read as a damping).
STEADY_STIFFNESS = 0.05
#: … and on a sample whose ratio f / (p − p_0) is within this many of its residuals' standard
#: deviations of k_e (a surface that has just begun to change is a surprise first).
INNOVATION_GATE = 3.0


@dataclass(frozen=True)
class EnvironmentEstimate:
    """One moment's estimate: k_e [N/m], c_e [N·s/m], their standard errors, the rest point
    [m] (None while it is being found) and the samples taken."""

    stiffness_N_per_m: float
    damping_Ns_per_m: float
    stiffness_std_N_per_m: float
    damping_std_Ns_per_m: float
    rest_point_m: float | None
    samples: int

    @property
    def stiffness_relative_std(self) -> float:
        """σ(k_e) / |k_e|: the confidence measure (inf before an estimate)."""
        k = abs(self.stiffness_N_per_m)
        return self.stiffness_std_N_per_m / k if k > 0 else float("inf")


class ScalarRLS:
    """y = θ φ by recursive least squares with forgetting λ: θ, its covariance (scaled by the
    residuals' exponentially weighted variance) and the samples taken."""

    def __init__(self, forgetting: float, initial_covariance: float, max_covariance: float):
        self.forgetting, self.max_cov = forgetting, max_covariance
        self.theta, self.cov, self.var, self.n = 0.0, initial_covariance, 0.0, 0

    def update(self, phi: float, y: float) -> None:
        lam = self.forgetting if self.cov < self.max_cov else 1.0
        gain = self.cov * phi / (lam + phi * self.cov * phi)
        err = y - self.theta * phi
        self.theta += gain * err
        self.cov = (self.cov - gain * phi * self.cov) / lam
        self.n += 1
        w = max(1.0 / self.n, 1.0 - self.forgetting)
        self.var = (1.0 - w) * self.var + w * err * err

    @property
    def std(self) -> float:
        return float(np.sqrt(max(self.cov, 0.0) * self.var)) if self.n > 1 else float("inf")


class EnvironmentRLS:
    """The three-stage estimator of the module. ``start(p)`` begins at a contact; ``update(p,
    v, f)`` takes one sample; :attr:`estimate` is the present one. Covariances are not
    forgotten beyond ``max_covariance`` (no wind-up while the regressors stand still)."""

    def __init__(
        self,
        forgetting: float = 0.99,
        rest_samples: int = 100,
        *,
        rest_min_rise_N: float = 3.0,
        damping_forgetting: float = 0.999,
        damping_min_speed_m_s: float = 2e-3,
        initial_covariance: float = 1e4,
        max_covariance: float = 1e6,
    ) -> None:
        for name, lam in (("forgetting", forgetting), ("damping_forgetting", damping_forgetting)):
            if not 0.0 < lam <= 1.0:
                raise ValueError(f"{name} must be in (0, 1], got {lam}")
        if rest_samples < 3:
            raise ValueError(f"rest_samples must be at least 3, got {rest_samples}")
        self.forgetting = forgetting
        self.rest_samples = rest_samples
        self.rest_min_rise_N = rest_min_rise_N
        self.damping_forgetting = damping_forgetting
        self.damping_min_speed_m_s = damping_min_speed_m_s
        #: c_e is fitted from this many stage-2 samples on, once k_e has settled (two of its
        #: memories, 2 / (1 − λ))
        self.damping_after_samples = round(2.0 / max(1.0 - forgetting, 1e-6))
        self.initial_covariance = initial_covariance
        self.max_covariance = max_covariance
        self.reset()

    def reset(self) -> None:
        """Forget everything: no contact, no estimate."""
        self.p_ref_m: float | None = None
        self.rest_point_m: float | None = None
        self._rest_theta = np.zeros(2)  # stage 1: [k P_SCALE, f_0]
        self._rest_P = np.eye(2) * self.initial_covariance
        self._rest_var = 0.0
        self._rest_force_range_N = (np.inf, -np.inf)  # stage 1's lowest and highest force
        self._k = ScalarRLS(self.forgetting, self.initial_covariance, self.max_covariance)
        self._c = ScalarRLS(self.damping_forgetting, self.initial_covariance, self.max_covariance)
        self.samples = 0
        self._k_then, self._k_steady = 0.0, False  # k_e a memory ago; whether it held since

    @property
    def started(self) -> bool:
        return self.p_ref_m is not None

    @property
    def tracking_samples(self) -> int:
        """Samples since the rest point was found (stage 2's)."""
        return self._k.n

    def start(self, p_ref_m: float) -> None:
        """Begin at a contact whose penetration is ``p_ref_m`` now (everything restarts)."""
        self.reset()
        self.p_ref_m = p_ref_m

    def update(self, p_m: float, v_m_s: float, f_N: float) -> None:
        """Take one sample: penetration, its rate, the measured force."""
        if self.p_ref_m is None:
            raise RuntimeError("EnvironmentRLS.update before start()")
        self.samples += 1
        if self.rest_point_m is None:
            self._rest_step(np.array([(p_m - self.p_ref_m) / P_SCALE_M, 1.0]), f_N)
            return
        d = (p_m - self.rest_point_m) / P_SCALE_M  # the penetration [mm]
        if d < MIN_PENETRATION_MM:  # at the surface: the ratio is all noise
            return
        innovation = f_N / d - self._k.theta  # before the update: the ratio's surprise
        usual = innovation * innovation <= INNOVATION_GATE**2 * self._k.var
        self._k.update(1.0, f_N / d)
        memory = self.damping_after_samples // 2
        if self._k.n % memory == 0:  # k_e steady over its last memory (a surface not changing)
            k_then, self._k_then = self._k_then, self._k.theta
            self._k_steady = abs(self._k.theta - k_then) <= STEADY_STIFFNESS * abs(self._k.theta)
        settled = self._k.n >= self.damping_after_samples and self._k_steady and usual
        if settled and abs(v_m_s) >= self.damping_min_speed_m_s:  # else k_e's lag reads as c_e
            self._c.update(v_m_s / V_SCALE_M_S, f_N - self._k.theta * d)

    def _rest_step(self, phi: np.ndarray, f_N: float) -> None:
        """Stage 1: a least-squares step on f = k (p − p_ref) + f_0 (no forgetting); at
        ``rest_samples``, once the force has risen, the rest point p_0 = p_ref − f_0 / k."""
        P = self._rest_P
        Pphi = P @ phi
        gain = Pphi / (1.0 + phi @ Pphi)
        err = f_N - float(phi @ self._rest_theta)
        self._rest_theta = self._rest_theta + gain * err
        self._rest_P = P - np.outer(gain, Pphi)
        self._rest_var += (err * err - self._rest_var) / self.samples
        lo, hi = self._rest_force_range_N
        self._rest_force_range_N = lo, hi = min(lo, f_N), max(hi, f_N)
        k_scaled, f0 = self._rest_theta
        excited = hi - lo >= self.rest_min_rise_N  # a contact begun in a hold shows no slope
        if self.samples >= self.rest_samples and excited and k_scaled > 0.0:
            assert self.p_ref_m is not None
            self.rest_point_m = self.p_ref_m - f0 / k_scaled * P_SCALE_M

    @property
    def estimate(self) -> EnvironmentEstimate:
        if self.rest_point_m is None:  # stage 1: the fit's slope, no damping yet
            P, var = self._rest_P, self._rest_var
            k, k_std = self._rest_theta[0], float(np.sqrt(max(P[0, 0], 0.0) * var))
            c, c_std = float("nan"), float("inf")
        else:
            k, k_std = self._k.theta, self._k.std
            c, c_std = self._c.theta, self._c.std
        return EnvironmentEstimate(
            stiffness_N_per_m=float(k / P_SCALE_M),
            damping_Ns_per_m=float(c / V_SCALE_M_S) if self._c.n else float("nan"),
            stiffness_std_N_per_m=k_std / P_SCALE_M,
            damping_std_Ns_per_m=c_std / V_SCALE_M_S,
            rest_point_m=self.rest_point_m,
            samples=self.samples,
        )


__all__ = ["EnvironmentEstimate", "EnvironmentRLS"]
