"""The camera between the moving obstacles and the potential field (``[perception]``, thesis
§8.3): the wiring of :mod:`ddarm.sensing.camera` and :mod:`ddarm.sensing.obstacle_estimate`
into a run.

:class:`Perception` watches the moving obstacles of the run's potential-field law (the law
itself, or a supervisor's approach): the camera samples their true motion, the estimator
(``raw`` or ``kalman``) turns the delivered frames into centres at each tick's time, and the
law reads those (:meth:`~ddarm.control.potential_field.PotentialFieldController.perceive`),
never the truth. Each tick's estimated and true centres are kept for the run's log
(``obstacle_centre_est_world_m``, ``obstacle_centre_true_world_m``).

The camera's frames and the estimator are Python arithmetic a tick; a run with perception
takes the loop's general tick (:func:`ddarm.run.compiled_tick.compiles` says so), as a run
with moving obstacles already did.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ddarm.control.controller import Controller
from ddarm.control.potential_field import PotentialFieldController
from ddarm.control.supervisor import Supervisor
from ddarm.results.perception import PerceptionRecord
from ddarm.sensing.camera import Camera, CameraParams
from ddarm.sensing.obstacle_estimate import (
    ConstantVelocityKalman,
    HeldFrame,
    KalmanParams,
    ObstacleEstimator,
)

if TYPE_CHECKING:
    from ddarm.scenario.schema import PerceptionConfig


def perceiving_law(law: Controller) -> PotentialFieldController | None:
    """The potential-field law whose moving obstacles a camera feeds: ``law`` itself or a
    supervisor's approach; None if neither is one."""
    if isinstance(law, PotentialFieldController):
        return law
    if isinstance(law, Supervisor) and isinstance(law.approach, PotentialFieldController):
        return law.approach
    return None


class Perception:
    """A camera watching ``law``'s moving obstacles, an estimator of their centres, and the
    (n_ticks, obstacles, 3) columns of both [m] (NaN: not recorded yet, or a planar obstacle's
    z). Built once per run; :meth:`reset` starts it again (with another seed)."""

    def __init__(
        self, config: PerceptionConfig, law: PotentialFieldController, seed: int, n_ticks: int
    ) -> None:
        if not law.moving:
            raise ValueError("the potential-field law has no moving obstacle to watch")
        self.config = config
        self.law = law
        self.dims = [d for _, d in law.moving]
        ends = np.cumsum([0, *self.dims])
        self._slices = [slice(int(a), int(b)) for a, b in itertools.pairwise(ends)]
        self._prior = np.concatenate(
            [np.asarray(m.spec_centre, dtype=float) for m, _ in law.moving]
        )
        self.estimated_world_m = np.full((n_ticks, len(self.dims), 3), np.nan)
        self.true_world_m = np.full((n_ticks, len(self.dims), 3), np.nan)
        self.shapes = tuple(m.obstacle.shape for m, _ in law.moving)
        self._build(seed)
        law.perceive(self)

    def _build(self, seed: int) -> None:
        c = self.config
        params = CameraParams(
            c.rate_hz, c.latency_s, c.noise_m, c.dropout_p, c.dropout_burst_frames
        )
        self.camera = Camera(params, self.true_centres, seed)
        self.estimator: ObstacleEstimator
        if c.estimator == "raw":
            self.estimator = HeldFrame(self._prior)
        else:
            kalman = KalmanParams(c.process_noise_m2_per_s3, c.noise_m)
            self.estimator = ConstantVelocityKalman(kalman, self._prior)
        self._t_s: float | None = None
        self._seen: list[np.ndarray] = []
        self.first_frame_s: float | None = None  # the first tick's time a frame was there

    def reset(self, seed: int) -> None:
        """Before the first frame, its streams drawn from ``seed``; the columns cleared."""
        self._build(seed)
        self.estimated_world_m[:] = np.nan
        self.true_world_m[:] = np.nan

    def replay(self, times_s: np.ndarray, seed: int) -> None:
        """The camera and estimator taken again through the ticks at ``times_s``, its columns
        left empty: what a run recovered from its checkpoint (:mod:`ddarm.run.recover`) needs
        of them for its metrics (the frames taken and lost, the first frame's tick). The
        frames depend on the seed and the obstacles' motion only, not on the arm."""
        self.reset(seed)
        for t in times_s:
            self.centres_at(float(t))

    def true_centres(self, t_s: float) -> np.ndarray:
        """Every watched coordinate (m,) [m] at ``t_s``: the obstacles' true motion, which
        only the camera and the log read."""
        return np.concatenate([m.motion.centre_at(t_s, m.spec_centre) for m, _ in self.law.moving])

    def centres_at(self, t_s: float) -> Sequence[np.ndarray]:
        """Each obstacle's estimated centre (d,) [m] at ``t_s`` (the law's
        :class:`~ddarm.control.potential_field.ObstacleCentres`): the frames delivered by
        then handed to the estimator, once per time."""
        if t_s != self._t_s:
            for frame in self.camera.delivered_until(t_s):
                self.estimator.update(frame)
                if self.first_frame_s is None:
                    self.first_frame_s = t_s
            flat = self.estimator.estimate(t_s)
            self._seen = [flat[s] for s in self._slices]
            self._t_s = t_s
        return self._seen

    def record(self, k: int, t_s: float) -> None:
        """Tick ``k``'s estimated and true centres into row k of the columns."""
        seen = self.centres_at(t_s)
        true = self.true_centres(t_s)
        for i, (s, d) in enumerate(zip(self._slices, self.dims, strict=True)):
            self.estimated_world_m[k, i, :d] = seen[i]
            self.true_world_m[k, i, :d] = true[s]

    def log_record(self) -> PerceptionRecord:
        """What the run's log takes of it: the columns (views), the shapes, the frame counts."""
        return PerceptionRecord(
            estimated_world_m=self.estimated_world_m,
            true_world_m=self.true_world_m,
            shapes=self.shapes,
            frames_taken=self.camera.taken,
            frames_lost=self.camera.lost,
            estimator=self.config.estimator,
            first_frame_s=self.first_frame_s,
        )


__all__ = ["Perception", "perceiving_law"]
