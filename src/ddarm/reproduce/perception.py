"""Obstacles seen by a camera (``ddarm reproduce perception``; thesis §8.3: "realtime visual
feedback of object position for artificial potential update").

``full_task_moving``'s post, made faster: the same path (0.18 m along x) in less time, arriving
at its end at 5.0 s as the shipped scenario's does, so that it sweeps through the tool's way up
to the well as the tool gets there. At each speed the tool's minimum clearance from the true
post (``metrics.perception.min_clearance_m``: the signed distance from the tool tip, the point
the potential keeps out, to the box) is taken with the potential fed

- the true centre (no ``[perception]``: the law reads the post's motion),
- a 30 Hz camera's frames, 50 ms late, 2 mm of noise, the latest one held (``raw``),
- the same frames through the constant-velocity Kalman predictor (``kalman``, q = 3 m²/s³),

the two camera runs over :data:`CAMERA_SEEDS` (the camera's noise is the seed's; the true run
does not depend on it). The claim's speed is the first of :data:`SPEED_FACTORS` at which the raw
estimate lets the tool touch the post (mean clearance over the seeds ≤ 0: the potential's point
reaches the surface it is meant to keep it from). There the predictor's mean clearance must be
within 20 % of the true run's. The tool tip's 10 mm sphere sits on that point, so it meets a
vertical face at a clearance of 10 mm; the claim reports where the raw estimate first came
that close too.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from ddarm.potentials.spec import ObstacleSpec, build_obstacle
from ddarm.reproduce.claims import Claim, ClaimSet, overlaid, run_cached
from ddarm.results.perception import clearance_m
from ddarm.results.runlog import RunLog
from ddarm.scenario import load_scenario
from ddarm.scenario.overrides import toml_value

CLAIMS = ClaimSet()

SCENARIO = "full_task_moving"
#: the runs stop after the post's crossing and the contact (about 5.4 s)
RUN = ("duration_s=5.5",)
#: the claim's camera, stated (the [perception] defaults)
CAMERA = ("perception.rate_hz=30.0", "perception.latency_s=0.05", "perception.noise_m=0.002")
#: the predictor's process noise [m²/s³] (the default)
PROCESS_NOISE_M2_PER_S3 = 3.0
#: the post's speed, as a multiple of the shipped scenario's (0.051 m/s)
SPEED_FACTORS = (1.0, 4.0, 6.0, 8.0, 10.0, 12.0)
#: the camera's seeds: each draws other noise
CAMERA_SEEDS = (1, 2, 3, 4, 5, 6, 7, 8)
#: the raw estimate "touches" at a mean clearance at or below this [m]
TOUCH_M = 0.0
#: the tool tip sphere's radius [m]: the sphere meets a vertical face at this clearance
TIP_RADIUS_M = 0.01
#: the predictor's mean clearance within this share of the true run's
BOUND = 0.2


@dataclass(frozen=True)
class SpeedRow:
    """The minimum clearances [m] at one speed: the true run's, and the raw estimate's and the
    predictor's at each camera seed."""

    factor: float
    speed_m_s: float
    true_m: float
    raw_m: tuple[float, ...]
    kalman_m: tuple[float, ...]

    @property
    def raw_mean_m(self) -> float:
        return float(np.mean(self.raw_m))

    @property
    def kalman_mean_m(self) -> float:
        return float(np.mean(self.kalman_m))


@cache
def _obstacles(overlay: tuple[str, ...]) -> tuple[list[dict[str, Any]], int]:
    """The scenario's obstacle tables as written, and the index of the one that moves."""
    sc = load_scenario(SCENARIO, list(overlay)).scenario
    tables = sc.controller.gains["approach_gains"]["obstacles"]
    moving = [i for i, o in enumerate(tables) if "motion" in o]
    if len(moving) != 1 or "waypoints" not in tables[moving[0]]["motion"]:
        raise ValueError(f"{SCENARIO} should have one obstacle moving by waypoints")
    return [dict(o) for o in tables], moving[0]


def _scaled(factor: float) -> list[dict[str, Any]]:
    """The obstacles with the post's waypoints t → t_end − (t_end − t) / factor: the same path,
    ``factor`` times as fast, at its end at the same time."""
    tables, i = _obstacles(tuple(overlaid()))
    post = dict(tables[i])
    w = post["motion"]["waypoints"]
    end = w[-1][0]
    post["motion"] = {"waypoints": [[end - (end - p[0]) / factor, *p[1:]] for p in w]}
    return [*tables[:i], post, *tables[i + 1 :]]


def post_override(factor: float) -> str:
    """The ``--set`` text that makes the post ``factor`` times as fast."""
    return f"controller.gains.approach_gains.obstacles={toml_value(_scaled(factor))}"


def post_spec(factor: float) -> ObstacleSpec:
    """The moving post at ``factor`` times its speed."""
    _, i = _obstacles(tuple(overlaid()))
    return ObstacleSpec(**_scaled(factor)[i])


def post_speed_m_s(factor: float) -> float:
    """The post's speed along its path [m/s] at ``factor``."""
    w = np.asarray(post_spec(1.0).motion.waypoints)  # type: ignore[union-attr]
    length = float(np.linalg.norm(np.diff(w[:, 1:], axis=0), axis=1).sum())
    return factor * length / float(w[-1, 0] - w[0, 0])


def true_run(factor: float) -> RunLog:
    return run_cached(SCENARIO, *RUN, post_override(factor))


def camera_run(factor: float, estimator: str, seed: int) -> RunLog:
    sets = [*CAMERA, f'perception.estimator="{estimator}"', f"seed={seed}"]
    if estimator == "kalman":
        sets.append(f"perception.process_noise_m2_per_s3={PROCESS_NOISE_M2_PER_S3}")
    return run_cached(SCENARIO, *RUN, post_override(factor), *sets)


def true_clearance_m(log: RunLog, factor: float) -> float:
    """The minimum clearance of a run without a camera from the true post (as
    ``metrics.perception`` measures it)."""
    spec = post_spec(factor)
    assert spec.motion is not None
    t, x = log.arrays["t_s"], log.arrays["x_tool_world_m"]
    centres = np.array([spec.motion.centre_at(float(ti), spec.centre) for ti in t])
    return float(clearance_m(build_obstacle(spec).shape, x, centres).min())


def _seen_clearance_m(log: RunLog) -> float:
    value = log.metrics["perception"]["min_clearance_m"]
    if value is None or log.error is not None:
        raise ValueError(f"no clearance: {log.error}")
    return float(value)


@cache
def _row(factor: float, overlay: tuple[str, ...]) -> SpeedRow:
    return SpeedRow(
        factor,
        post_speed_m_s(factor),
        true_clearance_m(true_run(factor), factor),
        tuple(_seen_clearance_m(camera_run(factor, "raw", s)) for s in CAMERA_SEEDS),
        tuple(_seen_clearance_m(camera_run(factor, "kalman", s)) for s in CAMERA_SEEDS),
    )


def speed_row(factor: float) -> SpeedRow:
    """The clearances at ``factor`` times the post's speed (runs cached)."""
    return _row(factor, tuple(overlaid()))


def _mm(values: tuple[float, ...]) -> str:
    return f"{1e3 * np.mean(values):.1f} mm ({1e3 * min(values):.1f} to {1e3 * max(values):.1f})"


@CLAIMS.claim("perception_predictor", "perception.1")
def perception_predictor() -> Claim:
    """Raised until the raw 30 Hz, 50 ms estimate lets the tool touch the post (mean
    clearance over the camera seeds ≤ 0), the post's speed is where the constant-velocity
    predictor keeps the mean minimum clearance within 20 % of the true-position run's."""
    rows = []
    for factor in SPEED_FACTORS:
        rows.append(speed_row(factor))
        if rows[-1].raw_mean_m <= TOUCH_M:
            break
    hit = rows[-1]
    near = next((r for r in rows if r.raw_mean_m <= TIP_RADIUS_M), hit)
    seeds = len(CAMERA_SEEDS)
    thesis = (
        "§8.3 leaves visual feedback of object position to future work; here: where a raw "
        "30 Hz, 50 ms, 2 mm camera lets the tool touch the post, a constant-velocity predictor "
        "keeps the minimum clearance within 20 % of the true position's"
    )
    if hit.raw_mean_m > TOUCH_M:
        return Claim("perception.1", "a latency-compensating predictor keeps the clearance",
                     thesis, f"the raw estimate never touched up to {hit.speed_m_s:.2f} m/s "
                     f"(mean {_mm(hit.raw_m)})", False)  # fmt: skip
    ratio = hit.kalman_mean_m / hit.true_m
    ok = abs(hit.kalman_mean_m - hit.true_m) <= BOUND * hit.true_m
    within = sum(abs(k - hit.true_m) <= BOUND * hit.true_m for k in hit.kalman_m)
    simulated = (
        f"touch at {hit.speed_m_s:.3f} m/s ({hit.factor:g}x the post's): true position "
        f"{1e3 * hit.true_m:.1f} mm; raw {_mm(hit.raw_m)}; predictor {_mm(hit.kalman_m)}, "
        f"{ratio:.0%} of the true run's ({within} of {seeds} seeds within 20 %). The tip's "
        f"10 mm sphere meets the post from {near.speed_m_s:.3f} m/s on the raw estimate "
        f"(true {1e3 * near.true_m:.1f} mm; raw {_mm(near.raw_m)}; predictor "
        f"{_mm(near.kalman_m)}). Means over {seeds} camera seeds (min to max)"
    )
    return Claim("perception.1", "a latency-compensating predictor keeps the clearance",
                 thesis, simulated, ok)  # fmt: skip


def perception_figures(out_dir: Path) -> list[Path]:
    """The claim's figure (:mod:`ddarm.viz.perception_plots`): the minimum clearance against
    the post's speed for the true position, the raw estimate and the predictor; and, at the
    claim's speed, the post's estimated and true x against time (the scenario's seed)."""
    from ddarm.viz import perception_plots as plots  # lazy: defers matplotlib

    rows = [speed_row(f) for f in SPEED_FACTORS]
    touch = next((r for r in rows if r.raw_mean_m <= TOUCH_M), rows[-1])
    seed = load_scenario(SCENARIO, overlaid()).scenario.seed
    traces = {e: camera_run(touch.factor, e, seed).arrays for e in ("raw", "kalman")}
    return [
        plots.clearance_figure(
            np.array([r.speed_m_s for r in rows]),
            np.array([r.true_m for r in rows]),
            np.array([r.raw_m for r in rows]),
            np.array([r.kalman_m for r in rows]),
            touch.speed_m_s,
            BOUND,
            TIP_RADIUS_M,
            traces,
            out_dir / "perception_1_clearance.png",
        )
    ]


__all__ = [
    "CLAIMS",
    "SPEED_FACTORS",
    "SpeedRow",
    "perception_figures",
    "perception_predictor",
    "post_override",
    "post_speed_m_s",
    "speed_row",
    "true_clearance_m",
]
