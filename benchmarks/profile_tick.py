"""What the loop adds to the physics, per tick and per call (``python benchmarks/profile_tick.py``).

For a scenario (the press by default), in one process:

- the loop's overhead per tick: (full loop − bare physics) / ticks, best of ``REPEATS``
  alternating runs (the pair ``bench_loop.py`` times), through the tick compiled whole
  (``ddarm.run.compiled_tick``, where the scenario's law has one) and through the general tick
  (which a user's Python law takes);
- each call the general tick makes, timed alone ``CALLS`` times at the state of the run's
  middle tick: the reference sample, the law's ``compute``, the sensors' ``observe`` (and
  inside it the resolvers, the velocity and Pinocchio's evaluation, which a steady press
  mostly skips), the force sample, the compiled actuation, the stability check, a row of the
  recorder and the physics' substeps.

A call timed alone runs with the interpreter's caches warm; in the loop, MuJoCo's step
evicts them between ticks, so the sum of the calls is less than the overhead measured in the
loop. The difference is the cost of the tick function's own lines and of the colder caches.

Last, the floor of a compiled tick: each tick one numba call that writes the motors and
records a row (with as many arrays as the loop's kernels take), then the physics split at the
force sample as the loop splits it; and the same with one Pinocchio evaluation a tick. Its
ratio to bare physics is what a tick compiled whole (sensors, law, actuation) could reach.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import mujoco
import numba
import numpy as np
from bench_loop import bare_physics

from ddarm.run import loop
from ddarm.scenario import load_scenario

REPEATS = 7
CALLS = 3000


def per_call_us(fn: Callable[[], object], calls: int = CALLS) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls * 1e6


def overhead(name: str, duration_s: float, compiled: bool = True) -> tuple[int, float, float]:
    """(ticks, bare µs per tick, full loop µs per tick), best of REPEATS alternating runs,
    through the tick compiled whole where the scenario's law has one (``compiled``), or the
    general tick."""
    over = [f"duration_s={duration_s:g}"]
    loop.run(loop.build(load_scenario(name, ["duration_s=0.1"])))  # compile, warm up
    tau = loop.run(loop.build(load_scenario(name, over))).arrays["tau_Nm"]
    bare, full = [], []
    for _ in range(REPEATS):
        bare.append(bare_physics(loop.build(load_scenario(name, over)), tau))
        sim = loop.build(load_scenario(name, over))
        sim.compiled = compiled
        full.append(loop.run(sim).wall_time_s)
    n = len(tau)
    return n, min(bare) / n * 1e6, min(full) / n * 1e6


def calls(name: str, duration_s: float) -> dict[str, float]:
    """Each call of the tick, alone, at the middle tick's state [µs]."""
    sim = loop.build(load_scenario(name, [f"duration_s={duration_s:g}"]))
    sim.reset()
    for _ in range(sim.n_ticks // 2):
        sim.step()
    obs, k = sim.observation, sim.tick
    assert obs is not None
    law, refs, sensors, plant = sim.controller, sim._refs, sim.sensors, sim.plant
    rec, d = sim._recorder, plant.data
    ref = refs.sample(k)
    cmd = law.compute(obs, ref)
    kin = obs.kin
    bound = sensors._bound
    step = plant.stepper()
    t = k * sim.period_s
    actuated = (cmd.tau_joint_Nm, cmd.force_world_N, kin.gravity_Nm, kin.J_tool_world, k,
                rec.tau_Nm, rec.force_cmd_world_N)  # fmt: skip
    return {
        "reference sample": per_call_us(lambda: refs.sample(k)),
        "law compute": per_call_us(lambda: law.compute(obs, ref)),
        "sensors observe": per_call_us(lambda: sensors.observe(k, t)),
        "  resolvers": per_call_us(lambda: bound[0](k)),
        "  velocity": per_call_us(lambda: bound[1](k)),
        "  Pinocchio evaluate (when a reading changed)": per_call_us(lambda: bound[3](obs.q)),
        "force sample": per_call_us(lambda: sensors.sample_force(t)),
        "actuate (compiled)": per_call_us(lambda: plant.actuate(*actuated)),
        "stability check": per_call_us(lambda: plant.check_stable(t)),
        "record qpos and qvel": per_call_us(
            lambda: (rec.qpos.__setitem__(k, d.qpos), rec.qvel.__setitem__(k, d.qvel))
        ),
        f"physics, {sim.substeps} substeps": per_call_us(lambda: step(sim.substeps), 300),
    }


@numba.njit(cache=True)
def _compiled_tick(
    qpos: np.ndarray,
    qvel: np.ndarray,
    ctrl: np.ndarray,
    rec_q: np.ndarray,
    rec_qd: np.ndarray,
    rec_tau: np.ndarray,
    tau_all: np.ndarray,
    k: int,
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
) -> float:
    """A stand-in for a whole compiled tick: the motors written and a row recorded."""
    for j in range(ctrl.shape[0]):
        ctrl[j] = tau_all[k, j]
        rec_tau[k, j] = tau_all[k, j]
    for j in range(qpos.shape[0]):
        rec_q[k, j] = qpos[j]
    for j in range(qvel.shape[0]):
        rec_qd[k, j] = qvel[j]
    return a[0] + b[0] + c[0] + d[0]


def compiled_floor(name: str, duration_s: float) -> tuple[float, float]:
    """(one compiled call a tick, the same with one Pinocchio evaluation) over bare physics,
    best of REPEATS alternating runs, replaying the loop's torques."""
    over = [f"duration_s={duration_s:g}"]
    tau = loop.run(loop.build(load_scenario(name, over))).arrays["tau_Nm"]

    def floor(pinocchio: bool) -> float:
        sim = loop.build(load_scenario(name, over))
        m, dt = sim.plant.model, sim.plant.data
        n, nsub = len(tau), sim.substeps
        rec_q, rec_qd, rec_tau = np.zeros((n, m.nq)), np.zeros((n, m.nv)), np.zeros_like(tau)
        spare = [np.zeros(3) for _ in range(4)]
        evaluate, q = sim.sensors.arm.evaluate, np.zeros(sim.plant.layout.n_arm)
        split = nsub // 2
        t0 = time.perf_counter()
        for k in range(n):
            _compiled_tick(dt.qpos, dt.qvel, dt.ctrl, rec_q, rec_qd, rec_tau, tau, k, *spare)
            if pinocchio:
                evaluate(q)
            mujoco.mj_step(m, dt, split)
            mujoco.mj_step(m, dt, nsub - split)
        return time.perf_counter() - t0

    bare, plain, with_pin = [], [], []
    for _ in range(REPEATS):
        bare.append(bare_physics(loop.build(load_scenario(name, over)), tau))
        plain.append(floor(False))
        with_pin.append(floor(True))
    return min(plain) / min(bare), min(with_pin) / min(bare)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default="press_soft")
    ap.add_argument("--duration-s", type=float, default=10.0)
    a = ap.parse_args()
    for compiled in (True, False):
        n, bare, full = overhead(a.scenario, a.duration_s, compiled)
        how = "the tick compiled whole where it applies" if compiled else "the general tick"
        print(f"{a.scenario}, {n} ticks, {how}: bare physics {bare:.1f} µs/tick, "
              f"full loop {full:.1f} µs/tick")  # fmt: skip
        print(f"  the loop's overhead: {full - bare:.1f} µs/tick (ratio {full / bare:.2f})")
    print("the general tick's calls:")
    each = calls(a.scenario, a.duration_s)
    for label, us in each.items():
        print(f"  {label:48s} {us:6.2f} µs")
    top = [v for k, v in each.items() if not k.startswith(" ") and not k.startswith("physics")]
    print(f"  {'sum of the calls (warm caches)':48s} {sum(top):6.2f} µs")
    plain, with_pin = compiled_floor(a.scenario, a.duration_s)
    print(f"  a tick of one compiled call: {plain:.2f} x bare; with Pinocchio {with_pin:.2f}")


if __name__ == "__main__":
    main()
