"""The gymnasium environments' speed (``make bench``): env steps per second, one 300 Hz tick
each, for every task (``ddarm/Force-v0``, ``ddarm/Slide-v0``, ``ddarm/Insert-v0``).

- **single**: one environment in this process, per action space, under seeded random actions
  in [−1, 1] (an agent's exploration: its episodes end, and reset, as they do). Beside it, the
  bare physics of the same ticks, measured in the same run: each tick's logged state and
  torques replayed through ``mj_step`` (its substeps), as ``bench_loop.py`` and
  ``bench_contact.py`` take the floor. The ratio is what everything above MuJoCo costs per
  step: the sensors, the loop, the environment's action mapping, observation and reward;
- **async ×2**: ``gymnasium.make_vec(..., num_envs=2, vectorization_mode="async")`` on this
  machine's two cores, env steps (both workers') per second, and its speed over the single
  environment's (the ceiling is 2; each step is a round trip through two pipes).

Each figure is the best of ``REPEATS``, the cases alternating (this machine's speed drifts).
"""

from __future__ import annotations

import time

import gymnasium
import mujoco
import numpy as np

import ddarm  # registers the ids
from ddarm.run import loop

TASKS = ("ddarm/Force-v0", "ddarm/Slide-v0", "ddarm/Insert-v0")
ACTIONS = ("force", "wrench", "impedance")
STEPS = 1500  # env steps per measurement (5 simulated seconds)
REPEATS = 3


def _single(env: gymnasium.Env, seed: int) -> tuple[float, float, int]:
    """(env steps per second, the same ticks' bare physics per second, episodes begun) under
    seeded random actions."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1.0, 1.0, size=(STEPS, *env.action_space.shape))
    sim = env.unwrapped.sim
    env.reset(seed=seed)
    episodes, wall, physics, k0 = 1, 0.0, 0.0, 0
    t0 = time.perf_counter()
    for k, a in enumerate(actions):
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated or k == len(actions) - 1:
            wall += time.perf_counter() - t0  # the replay is not the env's time
            physics += _replay(sim, k + 1 - k0)
            k0 = k + 1
            t0 = time.perf_counter()
            if k < len(actions) - 1:
                env.reset()  # the env's time: an agent waits for it
                episodes += 1
    wall += time.perf_counter() - t0
    return STEPS / wall, STEPS / physics, episodes


def _replay(sim: loop.Simulation, ticks: int) -> float:
    """Seconds of ``mj_step`` for the episode's first ``ticks`` ticks, each from its logged
    state with its logged torques."""
    rec, m = sim.recorder, sim.plant.model
    d = mujoco.MjData(m)
    qpos, qvel, tau = rec.qpos[:ticks], rec.qvel[:ticks], rec.tau_Nm[:ticks]
    spent = 0.0
    for k in range(ticks):
        d.qpos[:] = qpos[k]
        d.qvel[:] = qvel[k]
        d.ctrl[:] = tau[k]
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=sim.substeps)
        spent += time.perf_counter() - t0
    return spent


def _async_steps_per_s(envs: gymnasium.vector.VectorEnv, seed: int) -> float:
    """Env steps per second of both workers (each vector step is two)."""
    rng = np.random.default_rng(seed)
    n = envs.num_envs
    actions = rng.uniform(-1.0, 1.0, size=(STEPS // n, *envs.action_space.shape))
    envs.reset(seed=[seed + i for i in range(n)])
    t0 = time.perf_counter()
    for a in actions:
        envs.step(a)  # a finished episode resets at its next step (gymnasium's autoreset)
    return len(actions) * n / (time.perf_counter() - t0)


def main() -> None:
    envs = {(t, a): gymnasium.make(t, action=a) for t in TASKS for a in ACTIONS}
    names = {t: envs[t, "force"].unwrapped.sim.resolved.scenario.name for t in TASKS}
    for env in envs.values():  # warm: the kernels compiled or loaded from numba's cache
        _single(env, 0)
    single = dict.fromkeys(envs, 0.0)
    bare = dict.fromkeys(envs, 0.0)
    episodes = dict.fromkeys(envs, 0)
    for r in range(REPEATS):
        for key, env in envs.items():
            rate, physics, n = _single(env, r + 1)
            single[key] = max(single[key], rate)
            bare[key] = max(bare[key], physics)
            episodes[key] = n
    vec = {}
    for t in TASKS:
        venv = gymnasium.make_vec(t, num_envs=2, vectorization_mode="async")
        try:
            _async_steps_per_s(venv, 0)  # warm the workers
            vec[t] = max(_async_steps_per_s(venv, r + 1) for r in range(REPEATS))
        finally:
            venv.close()
    print(f"gymnasium env steps/s (one 300 Hz tick each), best of {REPEATS}, {STEPS} steps "
          f"under random actions; ddarm {ddarm.__version__}")  # fmt: skip
    for t in TASKS:
        print(f"{t} (scenario {names[t]}):")
        for a in ACTIONS:
            print(f"  single, action={a:10s} {single[t, a]:6.0f} steps/s, "
                  f"{bare[t, a] / single[t, a]:5.2f} x its ticks' bare physics "
                  f"({bare[t, a]:6.0f} ticks/s; {episodes[t, a]} episodes)")  # fmt: skip
        print(f"  async x2, action=force     {vec[t]:6.0f} steps/s, "
              f"{vec[t] / single[t, 'force']:5.2f} x the single env's (ceiling 2)")  # fmt: skip


if __name__ == "__main__":
    main()
