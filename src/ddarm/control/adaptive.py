"""Integral force control whose gain is scheduled on the environment identified online
(§8.3: "environmental parameter identification done in real time … could provide on-line
estimation of proper gain values").

While in contact, recursive least squares (:class:`ddarm.control.estimation.EnvironmentRLS`)
estimates the surface's k_e and c_e from the measured force and the contact point's position (the
tool's, less the sensor's deflection f/k2). Once the surface's rest point is found, K_fi
follows ``margin`` times the lowest stability limit the scenario's own sampled-data loop model
predicts over the estimate's confidence interval, k̂_e / (1 + zσ) to k̂_e (1 + zσ) with σ its
relative standard error (:func:`ddarm.analysis.sampled.stiffness_schedule`): an uncertain
estimate gives the gain that is safe over all it may be. K_fi moves through a first-order
lag, and bumplessly (the integral term does not jump when K_fi does). A sinusoid on
the force reference (off by default) excites the regression during holds, for c_e.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import field

import numpy as np

from ddarm.control.controller import Command, ReferenceSample
from ddarm.control.estimation import EnvironmentRLS
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw
from ddarm.control.loop_model import LoopModel
from ddarm.control.position import PositionGains
from ddarm.errors import InputError
from ddarm.sensing import Observation

#: The sampled-data model's search bound for the integral gain (a surface on which it finds
#: no limit below this is scheduled as if this were the limit).
SEARCH_BOUND_K_FI = 500.0


@gains
class AdaptiveIntegralGains:
    """The integral law's K_fi until the estimate is confident, then ``margin`` × the predicted
    limit; the estimator's forgetting factor and confidence bound; the excitation."""

    k_fi: float = 15.0  # K_fi [1/s] until the estimate is confident
    margin: float = 0.5  # K_fi = margin × the limit predicted at the estimated k_e
    kv_Ns_per_m: float = 10.0
    forgetting: float = 0.99  # RLS forgetting factor λ per tick (memory ≈ 1 / (1 − λ) ticks)
    confidence_sigmas: float = 2.0  # z: the gain is safe over k̂_e (1 + zσ)^±1
    min_samples: int = 30  # samples since the rest point was found before K_fi is scheduled
    contact_force_N: float = 2.0  # identification runs while the measured force exceeds this
    rest_samples: int = 100  # samples of the approach that find the surface's rest point
    rest_min_rise_N: float = 3.0  # … over which the force must have risen at least this much
    #: amplitude of a sinusoid added to the force reference (0: none; identifies c_e in holds)
    excitation_N: float = 0.0
    excitation_hz: float = 2.0
    k_fi_min: float = 2.0  # the scheduled K_fi's bounds [1/s]
    k_fi_max: float = 300.0
    gain_time_constant_s: float = 0.1  # the scheduled K_fi's first-order lag
    schedule_min_N_per_m: float = 2000.0  # the stiffness grid the limits are computed on
    schedule_max_N_per_m: float = 2e6
    schedule_points: int = 16
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_positive("k_fi", self.k_fi, 1000.0)
        check_range("margin", self.margin, 0.05, 0.95)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)
        check_range("forgetting", self.forgetting, 0.9, 1.0)
        check_range("confidence_sigmas", self.confidence_sigmas, 0.0, 10.0)
        check_range("min_samples", self.min_samples, 3, 1e6)
        check_range("rest_samples", self.rest_samples, 3, 1e6)
        check_range("rest_min_rise_N", self.rest_min_rise_N, 0.0, 1e3)
        check_positive("contact_force_N", self.contact_force_N, 100.0)
        check_range("excitation_N", self.excitation_N, 0.0, 10.0)
        check_positive("excitation_hz", self.excitation_hz, 50.0)
        check_positive("k_fi_min", self.k_fi_min, 1000.0)
        check_range("k_fi_max", self.k_fi_max, self.k_fi_min, 1000.0)
        check_positive("gain_time_constant_s", self.gain_time_constant_s, 100.0)
        check_positive("schedule_min_N_per_m", self.schedule_min_N_per_m, 1e9)
        check_range("schedule_max_N_per_m", self.schedule_max_N_per_m,
                    self.schedule_min_N_per_m, 1e9)  # fmt: skip
        check_range("schedule_points", self.schedule_points, 2, 200)


class AdaptiveIntegralController(ExplicitForceController):
    """f = K_fi(k̂_e) ∫(f_c + d(t) − f_m) dt − K_v ẋ [N], d an optional sinusoid, K_fi(k̂_e) =
    margin × the sampled-data model's limit at the identified stiffness (see the module)."""

    law = "adaptive_integral"
    description = "integral force control, K_fi scheduled on the environment identified online"
    Gains = AdaptiveIntegralGains
    gains: AdaptiveIntegralGains
    needs_loop_model = True
    telemetry = (
        "stiffness_estimate_N_per_m",
        "stiffness_relative_std",
        "damping_estimate_Ns_per_m",
        "damping_std_Ns_per_m",
        "k_fi_per_s",
        "k_fi_target_per_s",
    )

    def setup(self) -> None:
        g = self.gains
        self.core = ExplicitForceLaw(0.0, 0.0, g.k_fi, g.kv_Ns_per_m, self.period_s)
        self.estimator = EnvironmentRLS(
            g.forgetting, g.rest_samples, rest_min_rise_N=g.rest_min_rise_N
        )
        self._loop_model: LoopModel | None = None  # handed in by the run
        self._schedule: tuple[np.ndarray, np.ndarray] | None = None
        self._sensor_stiffness_N_per_m = math.inf
        self._target = g.k_fi
        self._values = (math.nan, math.nan, math.nan, math.nan, g.k_fi, g.k_fi)

    def bind_loop_model(self, model: LoopModel) -> None:
        self._loop_model = model
        self._schedule = None

    def reset(self) -> None:
        super().reset()
        g = self.gains
        self.core.k_fi = g.k_fi
        self._target = g.k_fi
        self.estimator.reset()
        # the model's limits at the start of each run, not inside a tick: a reseeded run's
        # force samples fall elsewhere in the tick, and its model is another (the schedule is
        # cached per model in the process)
        self._schedule = None
        if self._loop_model is not None:
            self.schedule()
        self._values = (math.nan, math.nan, math.nan, math.nan, g.k_fi, g.k_fi)

    def schedule(self) -> tuple[np.ndarray, np.ndarray]:
        """The stiffness grid [N/m] and the model's K_fi limit on each (computed once)."""
        if self._schedule is None:
            model = self._loop_model
            if model is None:
                raise InputError(
                    "adaptive_integral schedules K_fi on the scenario's sampled-data loop model: "
                    "run it in a simulation (ddarm run, ddarm.Simulation), which hands it the "
                    "model"
                )
            g = self.gains
            self._sensor_stiffness_N_per_m = model.sensor_stiffness_N_per_m
            ks = np.geomspace(g.schedule_min_N_per_m, g.schedule_max_N_per_m, g.schedule_points)
            limits = model.stability_limits("integral", tuple(float(k) for k in ks))
            # no limit below the search's bound: the bound (500), which the K_fi bounds clip;
            # a limit of 0 (unstable at any gain) stays positive for the log-log interpolation
            # and its target falls to k_fi_min
            found = np.array([SEARCH_BOUND_K_FI if v is None else v for v in limits])
            self._schedule = (ks, np.maximum(found, 1e-9))
        return self._schedule

    def predicted_limit(self, stiffness_N_per_m: float) -> float:
        """The model's K_fi limit on a surface of this stiffness (log-log interpolation on the
        grid, held beyond its ends)."""
        ks, limits = self.schedule()
        k = min(max(stiffness_N_per_m, ks[0]), ks[-1])
        return float(np.exp(np.interp(np.log(k), np.log(ks), np.log(limits))))

    def safe_limit(self, low_N_per_m: float, high_N_per_m: float) -> float:
        """The lowest limit the model predicts for a stiffness between the two (the grid's
        points inside and the ends; beyond the grid, its end values)."""
        ks, limits = self.schedule()
        inside = limits[(ks > low_N_per_m) & (ks < high_N_per_m)]
        ends = [self.predicted_limit(k) for k in (low_N_per_m, high_N_per_m) if math.isfinite(k)]
        return float(min([*inside, *ends]))

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        g = self.gains
        n = ref.force_direction_world
        f = float(obs.f_world_N @ n)
        est_values = self._values[:4]
        rls = self.estimator
        if rls.started and rls.rest_point_m is None and f <= g.contact_force_N:
            rls.reset()  # contact lost while the rest point was being found: start again
        if ref.force_N > 0.0 and f > g.contact_force_N:
            self.schedule()  # the model's limits (and the sensor's k2) before the first sample
            p = float(obs.x_tool_world_m @ n) - f / self._sensor_stiffness_N_per_m
            if not rls.started:
                rls.start(p)
            rls.update(p, float(obs.xd_tool_world_m_s @ n), f)
            est = rls.estimate
            est_values = (est.stiffness_N_per_m, est.stiffness_relative_std,
                          est.damping_Ns_per_m, est.damping_std_Ns_per_m)  # fmt: skip
            if est.rest_point_m is not None and rls.tracking_samples >= g.min_samples:
                spread = 1.0 + g.confidence_sigmas * est.stiffness_relative_std
                k = est.stiffness_N_per_m
                limit = (
                    self.safe_limit(k / spread, k * spread)
                    if k > 0
                    else self.safe_limit(0.0, math.inf)
                )
                self._target = min(max(g.margin * limit, g.k_fi_min), g.k_fi_max)
        k_fi = self.core.k_fi
        k_fi += (self._target - k_fi) * min(1.0, self.period_s / g.gain_time_constant_s)
        self.core.retune_integral(k_fi)
        self._values = (*est_values, k_fi, self._target)
        if rls.started and ref.force_N > 0.0 and g.excitation_N > 0.0:
            d = g.excitation_N * math.sin(2.0 * math.pi * g.excitation_hz * ref.t_s)
            ref = ref._replace(force_N=ref.force_N + d)
        return super().compute(obs, ref)

    def telemetry_values(self) -> Sequence[float]:
        return self._values
