"""Full loop against bare physics, in one process (``make bench``).

Bare physics: ``mj_step`` with the same model and the same substeps per tick, replaying the
torques the loop sent to the motors, tick by tick: the same trajectory and the same contacts,
so the ratio is what the loop adds to the physics. Full loop: sensors, Pinocchio, controller
and recording (``ddarm.run.loop.run``'s tick loop, the time it reports as ``wall_time_s``).
Targets: full / bare <= 1.2 on the 10 s press; <= 1.4 on ``full_task`` (9 s: potentials in
free space, then impact, blend and integral force control; issue 26). Both run through the tick
compiled whole (``ddarm.run.compiled_tick``); the general tick, which a user's law takes, is
timed too, outside the targets. The two are timed
alternately, and each reported as the best of ``REPEATS`` runs, so that a busy machine slows
both alike; the median of the per-pair ratios is printed too.

Also printed, outside the target:
- the whole ``loop.run`` call, which adds the reference schedule before the ticks and the
  log's post-processing after them (true tool motion from the recorded states, metrics);
- the share of ticks whose resolver readings equal the previous tick's, which reuse
  Pinocchio's values instead of calling it (most of a steady press);
- the same press with that reuse switched off (``SensorSuite.reuse_unchanged``): Pinocchio
  called on every tick, as on an arm that moves.
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from ddarm.run import loop
from ddarm.scenario import load_scenario

REPEATS = 25
#: (scenario, its duration [s], Pinocchio reuse on, the target ratio or None)
CASES = (
    ("press_soft", 10.0, True, 1.2),
    ("press_soft", 10.0, False, None),
    ("full_task", 9.0, True, 1.4),
)
#: (scenario, duration [s]): the same runs through the general tick (a user's Python law)
GENERAL = (("press_soft", 10.0), ("full_task", 9.0))


def bare_physics(sim: loop.Simulation, tau_Nm: np.ndarray | None = None) -> float:
    """Seconds to step ``sim``'s plant through its ticks with the torques (n, 6) of a run of
    the loop written to the motors, as the loop writes them, and nothing else; without
    ``tau_Nm``, the press's torques held (gravity compensation minus the press: the floor's
    baseline)."""
    m, d = sim.plant.model, sim.plant.data
    ctrl, nsub = d.ctrl, sim.substeps
    if tau_Nm is None:
        held = np.zeros(len(ctrl))
        held[2] = 15.3 - 20.0
        tau_Nm = np.tile(held, (sim.n_ticks, 1))
    t0 = time.perf_counter()
    for tau in tau_Nm:
        ctrl[:] = tau
        mujoco.mj_step(m, d, nstep=nsub)
    return time.perf_counter() - t0


def compare(
    name: str,
    duration_s: float,
    reuse: bool,
    target: float | None,
    repeats: int = REPEATS,
    compiled: bool = True,
) -> None:
    over = [f"duration_s={duration_s:g}"]
    loop.run(loop.build(load_scenario(name, ["duration_s=0.1"])))  # compile, warm up
    tau = loop.run(loop.build(load_scenario(name, over))).arrays["tau_Nm"]
    bare_times, full_times, whole_times = [], [], []
    for _ in range(repeats):
        bare_times.append(bare_physics(loop.build(load_scenario(name, over)), tau))
        sim = loop.build(load_scenario(name, over))
        sim.sensors.reuse_unchanged = reuse
        sim.compiled = compiled
        t0 = time.perf_counter()
        log = loop.run(sim)
        whole_times.append(time.perf_counter() - t0)
        full_times.append(log.wall_time_s)
    bare, full, whole = min(bare_times), min(full_times), min(whole_times)
    ratios = [f / b for f, b in zip(full_times, bare_times, strict=True)]
    q = log.arrays["q_meas"]
    reused = float(np.mean(np.all(q[1:] == q[:-1], axis=1)))
    how = "" if reuse else ", Pinocchio called on every tick"
    how += "" if compiled else ", the general tick (as a user's Python law runs)"
    print(f"{name}, {log.sim_time_s:.0f} s simulated, {repeats} alternating runs{how}")
    print(f"  bare physics : best {bare:.3f} s  (real-time factor {log.sim_time_s / bare:.1f})")
    print(f"  full loop    : best {full:.3f} s  (real-time factor {log.sim_time_s / full:.1f})")
    print(
        f"  ratio full / bare: of bests {full / bare:.2f}, median {statistics.median(ratios):.2f}"
        + (f"  (target <= {target})" if target else "")
    )
    print(
        f"  whole loop.run call, schedule and post-processing included: best {whole:.3f} s"
        f"  ({whole / bare:.2f} x bare)"
    )
    if reuse:
        print(f"  ticks reusing the previous tick's Pinocchio values: {100 * reused:.0f} %")


def scipy_path() -> None:
    """``full_task`` with each obstacle's K and ∇K by the scipy path, as before issue 12 (the
    fields' path then, and the compiled evaluator's test oracle now)."""
    from ddarm.control.potential_field import PotentialFieldController
    from ddarm.potentials.field import Obstacle

    def gradient_at(self: Obstacle, point: np.ndarray, K_warm: np.ndarray) -> np.ndarray:
        K, dK = self.shape.pseudo_distance_gradient(point[None, :], self.alpha, self.beta)
        _, dU = self.energy(K, self.alpha)
        K_warm[:] = K
        return dU[0] * dK[0]

    compiled = Obstacle.gradient_at
    Obstacle.gradient_at = gradient_at  # type: ignore[method-assign]
    PotentialFieldController.fused = False
    try:
        print("before issue 12 (the scipy path in the loop):")
        compare("full_task", 9.0, True, None, repeats=3)
    finally:
        Obstacle.gradient_at = compiled  # type: ignore[method-assign]
        PotentialFieldController.fused = True


def main() -> None:
    for case in CASES:
        compare(*case)
    for name, duration_s in GENERAL:
        compare(name, duration_s, True, None, repeats=7, compiled=False)
    scipy_path()


if __name__ == "__main__":
    main()
