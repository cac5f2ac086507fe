"""The cheapest 300 Hz tick plain numpy can run on this plant, against bare physics.

Not ddarm's loop: the same work (resolvers, n-cycle velocity, Pinocchio Jacobian and gravity,
force rotation, the open-loop force law with PD on the other axes, torque mapping, one
recorded row, the split at the force sample, the warning check) written inline in numpy with
no objects, no checks and no generality. Its ratio to bare physics is the floor of any loop
whose per-tick arithmetic is numpy calls (about 0.5 µs each); it is why ddarm's loop compiles
that arithmetic with numba instead. ``bench_loop.py`` measures ddarm's own loop against the
same baseline. Run by ``make bench``.
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np
import pinocchio as pin

from ddarm.run import loop
from ddarm.scenario import load_scenario

REPEATS = 7
OVERRIDES = ["duration_s=10"]


def inline_tick_run(sim: loop.Simulation) -> float:
    m, d = sim.plant.model, sim.plant.data
    pm, pd, fid = sim.arm.model, sim.arm.data, sim.arm.tool_frame_id
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    omf = pd.oMf
    qpos, ctrl = d.qpos, d.ctrl
    q_arm, deflection = qpos[0:6], qpos[6:9]
    res = sim.sensors.resolvers
    vel = sim.sensors.velocity
    inv, step_q, scale = res.inv_resolution, res.resolution, vel.inv_span_s
    past = vel.past_slot * 6 + np.arange(6)  # flat indices into the ring
    depth = len(past)
    ring = np.tile(res.read(q_arm), (depth, 1))
    comp = sim.sensors.weight_compensation_N
    kp, kd = np.full(3, 2000.0), np.full(3, 80.0)
    kw = np.array([0, 0, 0, 5.0, 5.0, 5.0])
    dw = np.array([0, 0, 0, 0.15, 0.15, 0.15])
    n = np.array([0.0, 0.0, -1.0])
    free = np.eye(3) - np.outer(n, n)
    x_ref, xd_ref = sim.arm.tool_position(res.read(q_arm)), np.zeros(3)
    rows = np.zeros((sim.n_ticks, m.nq + 21))
    warn = d.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)]
    held = np.zeros(3)
    t0 = time.perf_counter()
    for k in range(sim.n_ticks):
        q = q_arm * inv
        np.rint(q, out=q)
        q *= step_q
        slot = k % depth
        ring[slot] = q
        qd = q - ring.take(past[slot])
        qd *= scale
        J = pin.computeFrameJacobian(pm, pd, q, fid, lwa)
        g = pin.computeGeneralizedGravity(pm, pd, q)
        H = omf[fid].homogeneous
        f_meas = H[:3, :3].dot(held)
        f_meas += comp
        xd = J[:3].dot(qd)
        e = kp * (x_ref - H[:3, 3])
        e += kd * (xd_ref - xd)
        f = free.dot(e)
        f += (20.0 - 10.0 * n.dot(xd)) * n
        tau = g - kw * q
        tau -= dw * qd
        tau[:3] += f.dot(J[:3, :3])
        ctrl[:] = tau
        row = rows[k]
        row[: m.nq] = qpos
        row[m.nq : m.nq + 6] = q
        row[m.nq + 6 : m.nq + 12] = qd
        row[m.nq + 12 : m.nq + 15] = f_meas
        row[m.nq + 15 :] = tau
        mujoco.mj_step(m, d, 4)
        held = -5e5 * deflection
        mujoco.mj_step(m, d, sim.substeps - 4)
        if warn.number:
            break
    return time.perf_counter() - t0


def bare_run(sim: loop.Simulation) -> float:
    from bench_loop import bare_physics

    return bare_physics(sim)


def main() -> None:
    inline, bare = [], []
    for _ in range(REPEATS):
        bare.append(bare_run(loop.build(load_scenario("press_soft", OVERRIDES))))
        inline.append(inline_tick_run(loop.build(load_scenario("press_soft", OVERRIDES))))
    ratios = [a / b for a, b in zip(inline, bare, strict=True)]
    print(f"floor: an inline Python tick on press_soft, 10 s, {REPEATS} alternating runs")
    print(f"  bare physics : best {min(bare):.3f} s")
    print(f"  inline tick  : best {min(inline):.3f} s")
    best = min(inline) / min(bare)
    print(f"  ratio of bests {best:.2f}, median ratio {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
