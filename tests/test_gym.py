"""The gymnasium environment: the API checker, a random and a proportional-law policy, and
that a seed fixes the episode."""

from __future__ import annotations

import warnings

import gymnasium  # the optional extra ddarm[gym]; the dev extra installs it, so it never skips
import numpy as np
from gymnasium.utils.env_checker import check_env

from ddarm.integrations.gym import OBSERVATION_SIZE, DdarmForceEnv

SCENARIO = "ch6_fig6_2_integral"
SHORT = {"duration_s": 1.0}


def test_passes_the_env_checker():
    """gymnasium's env_checker passes (two of its generic advisories filtered)."""
    env = DdarmForceEnv(SCENARIO, SHORT)
    with warnings.catch_warnings():
        # the action is a force in newtons, not normalized to [-1, 1]: the checker's advice
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space")
        # readings are unbounded (a force, a velocity): the checker advises finite bounds
        warnings.filterwarnings("ignore", message=".*Box observation space (min|max)imum value")
        check_env(env, skip_render_check=True)


def _episode(env: DdarmForceEnv, policy, seed: int, steps: int):
    obs, _ = env.reset(seed=seed)
    rewards, observations = [], [obs]
    for _ in range(steps):
        obs, r, terminated, truncated, info = env.step(policy(obs))
        rewards.append(r)
        observations.append(obs)
        assert not terminated, info
        if truncated:
            break
    return np.array(rewards), np.array(observations)


def test_a_random_and_a_proportional_policy_and_seeded_episodes():
    """A random and a proportional policy run; one seed gives one episode; P tracks."""
    env = DdarmForceEnv(SCENARIO, SHORT)
    assert env.observation_space.shape == (OBSERVATION_SIZE,) and env.action_space.shape == (1,)
    rng = np.random.default_rng(3)

    def random_policy(_obs):
        return rng.uniform(-30.0, 0.0, size=1)

    r_rand, _ = _episode(env, random_policy, seed=11, steps=300)

    # proportional force control with feedforward, K_fp = 0.2, on the -z axis (eq. 3.1)
    def proportional(obs):
        f_meas, f_ref, n = obs[18:21], obs[22], obs[23:26]
        f_c = f_ref * n[2]
        return np.array([f_c + 0.2 * (f_c - f_meas[2]) - 10.0 * obs[17]])

    r_p, obs_p = _episode(env, proportional, seed=11, steps=300)
    r_p2, obs_p2 = _episode(env, proportional, seed=11, steps=300)
    assert np.array_equal(obs_p, obs_p2) and np.array_equal(r_p, r_p2)  # the same seed
    _, obs_p3 = _episode(env, proportional, seed=12, steps=300)
    assert not np.array_equal(obs_p, obs_p3)  # another seed: other sensor noise
    # the proportional law tracks the 10 N step: its last 0.3 s error is small, the random
    # policy's is not
    assert -r_p[-91:-1].mean() < 2.0 < -r_rand[-91:-1].mean()
    log = env.log()
    assert len(log.arrays["t_s"]) == 300 and set(np.unique(log.arrays["mode"])) == {3}


def test_the_episode_ends_at_the_duration_and_on_instability():
    """Truncation at the duration, termination on a NaN command, a replaced reward."""
    env = DdarmForceEnv(SCENARIO, {"duration_s": 0.05})
    env.reset(seed=0)
    for k in range(15):
        _, _, terminated, truncated, _ = env.step(np.array([-5.0]))
        assert not terminated and truncated == (k == 14)
    env = DdarmForceEnv(SCENARIO, SHORT, reward=lambda obs, ref: 1.0)
    env.reset(seed=0)
    _, r, terminated, _, _ = env.step(np.array([-5.0]))
    assert r == 1.0  # a replaced reward
    _, _, terminated, _, info = env.step(np.array([np.nan]))
    assert terminated and "non-finite" in info["error"]


def test_gymnasium_makes_it_by_id():
    """gymnasium.make builds it by its registered id."""
    env = gymnasium.make(
        "ddarm.integrations.gym:ddarm/Force-v0", scenario=SCENARIO, overrides=SHORT
    )
    obs, _ = env.reset(seed=2)
    assert obs.shape == (OBSERVATION_SIZE,)
    assert env.step(np.array([-10.0]))[0].shape == (OBSERVATION_SIZE,)
