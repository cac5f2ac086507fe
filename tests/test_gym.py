"""The gymnasium environments: every task and action space passes the API checker without a
warning; ``import ddarm`` registers the ids without importing gymnasium or the simulation;
the actions' scaling to physical units; seeded episodes; the force, slide and insertion tasks'
rewards and ends; and the asynchronous vector environment."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium  # the optional extra ddarm[gym]; the dev extra installs it, so it never skips
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import ddarm  # registers the ids
from ddarm.control.position import PositionGains, PositionLaw
from ddarm.errors import ScenarioError, UnknownNameError
from ddarm.integrations.gym import OBSERVATION_SIZE, DdarmForceEnv
from ddarm.integrations.gym_actions import ActionScale
from ddarm.integrations.gym_registration import ENVIRONMENTS
from ddarm.integrations.gym_tasks import DdarmInsertEnv, DdarmSlideEnv, SlideParams

SCENARIO = "ch6_fig6_2_integral"
SHORT = {"duration_s": 1.0}
TASKS = ("ddarm/Force-v0", "ddarm/Slide-v0", "ddarm/Insert-v0")
ACTIONS = ("force", "wrench", "impedance")


@pytest.mark.parametrize("action", ACTIONS)
@pytest.mark.parametrize("env_id", TASKS)
def test_every_task_and_action_space_passes_the_env_checker_without_a_warning(env_id, action):
    """gymnasium's env_checker passes on each task × action space, and warns of nothing (no
    unnormalized action space, no infinite observation bound, no render or close advisory)."""
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        env = gymnasium.make(env_id, action=action)
        check_env(env.unwrapped)
        env.close()
    assert [str(w.message) for w in said] == []
    space = env.observation_space
    assert np.isfinite(space.low).all() and np.isfinite(space.high).all()
    assert env.action_space.low.min() == -1.0 and env.action_space.high.max() == 1.0


REGISTERED = """
import sys
{first}
ids = {ids!r}
assert all(i in gymnasium.registry for i in ids), sorted(gymnasium.registry)
assert not {{"mujoco", "pinocchio", "numba"}} & set(sys.modules), "heavy before make"
assert "ddarm.integrations.gym" not in sys.modules
env = gymnasium.make("ddarm/Insert-v0", overrides={{"duration_s": 0.05}})
env.reset(seed=0)
print(type(env.unwrapped).__name__)
"""


@pytest.mark.parametrize("first", ["ddarm", "gymnasium"])
def test_import_ddarm_registers_the_ids_lazily(first):
    """After ``import ddarm`` (before or after gymnasium's import), ``gymnasium.make`` knows the
    three ids; ``import ddarm`` loads no gymnasium, and no simulation module loads before
    ``make``."""
    imports = {
        "ddarm": 'import ddarm\nassert "gymnasium" not in sys.modules\nimport gymnasium',
        "gymnasium": "import gymnasium\nimport ddarm",
    }
    code = REGISTERED.format(first=imports[first], ids=list(ENVIRONMENTS))
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "DdarmInsertEnv"


def test_the_action_scales_map_to_physical_units_and_clip():
    """Each space's components map linearly (forces, offsets, torques) or geometrically
    (stiffness) onto its physical range, a = 0 at the centre; beyond ±1 is clipped."""
    s = ActionScale(("f", "k"), ("N", "N/m"), (-30.0, 10.0), (30.0, 5000.0), (False, True))
    u = s.to_physical(np.array([0.5, 0.0]))
    assert u == pytest.approx([15.0, np.sqrt(10.0 * 5000.0)])
    assert s.to_physical(np.array([-7.0, 3.0])) == pytest.approx([-30.0, 5000.0])
    env = gymnasium.make("ddarm/Insert-v0", action="impedance").unwrapped
    assert env.action_scale.names == (
        "stiffness_x_N_per_m", "stiffness_y_N_per_m", "stiffness_z_N_per_m",
        "offset_x_m", "offset_y_m", "force_z_N",
    )  # fmt: skip
    wrench = gymnasium.make("ddarm/Insert-v0", action="wrench").unwrapped.action_scale
    assert wrench.names[3:] == ("tau_j4_Nm", "tau_j5_Nm", "tau_j6_Nm")
    assert wrench.high == (30.0, 30.0, 30.0, 0.5, 0.5, 0.5)
    with pytest.raises(UnknownNameError, match="impedance"):
        gymnasium.make("ddarm/Insert-v0", action="impedence")


def test_each_action_is_its_documented_law():
    """The force action is the PD about the offset reference with the force on z; the wrench
    is the force on every axis and torques added to the wrist's PD; the impedance is
    f = f_c + K (x_r + δ − x) + D (ẋ_r − ẋ) with D = 2 ζ √(K m) from the arm's mass."""
    made = {a: gymnasium.make("ddarm/Slide-v0", action=a, damping_ratio=0.7).unwrapped
            for a in ACTIONS}  # fmt: skip
    env = made["force"]
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([0.0, 0.0, -0.4]))
    obs = env.sim.observation
    ref = env.sim.reference_schedule.sample(env.sim.tick)
    pd = PositionLaw(PositionGains())  # contact_slide's law: the default position gains
    f_pd, tau_pd = pd(obs, ref._replace(x_world_m=ref.x_world_m + np.array([0.005, -0.002, 0])))
    cmd = env.command(np.array([0.5, -0.2, -0.4]), obs, ref)
    assert cmd.force_world_N == pytest.approx([f_pd[0], f_pd[1], -20.0])
    assert cmd.tau_joint_Nm == pytest.approx(tau_pd)
    cmd = made["wrench"].command(np.array([0.1, -0.2, -0.4, 1.0, -1.0, 0.5]), obs, ref)
    assert cmd.force_world_N == pytest.approx([5.0, -10.0, -20.0])
    _, tau_w = pd(obs, ref)
    assert cmd.tau_joint_Nm - tau_w == pytest.approx([0, 0, 0, 1.0, -1.0, 0.5])
    imp = made["impedance"]
    a = np.array([0.0, 1.0, -1.0, 0.5, 0.0, -0.4])
    K = np.array([np.sqrt(10 * 5000), 5000.0, 10.0])
    m = imp.action_map.setup.arm_mass_kg
    D = 2 * 0.7 * np.sqrt(K * m)
    x_c = ref.x_world_m + np.array([0.005, 0.0, 0.0])
    expected = K * (x_c - obs.x_tool_world_m) + D * (ref.xd_world_m_s - obs.xd_tool_world_m_s)
    expected[2] -= 20.0
    assert imp.command(a, obs, ref).force_world_N == pytest.approx(expected)
    assert m == pytest.approx(np.diag(imp.sim.arm.arm_inertia(imp.sim.q0)))


def _episode(env, policy, seed: int, steps: int):
    obs, _ = env.reset(seed=seed)
    rewards, observations = [], [obs]
    for _ in range(steps):
        obs, r, terminated, truncated, info = env.step(policy(obs))
        rewards.append(r)
        observations.append(obs)
        assert not terminated, info
        assert env.observation_space.contains(obs)
        if truncated:
            break
    return np.array(rewards), np.array(observations)


def test_a_random_and_a_proportional_policy_and_seeded_episodes():
    """A random and a proportional policy run; one seed gives one episode; P tracks."""
    env = DdarmForceEnv(SCENARIO, SHORT)
    assert env.observation_space.shape == (OBSERVATION_SIZE,) and env.action_space.shape == (3,)
    rng = np.random.default_rng(3)

    def random_policy(_obs):
        return np.array([*rng.uniform(-1.0, 1.0, 2), rng.uniform(-0.15, 0.0)])

    r_rand, _ = _episode(env, random_policy, seed=11, steps=300)

    # proportional force control with feedforward, K_fp = 0.2, on the -z axis (eq. 3.1)
    def proportional(obs):
        f_meas, f_ref, n = obs[18:21], obs[22], obs[23:26]
        f_c = f_ref * n[2]
        return np.array([0.0, 0.0, (f_c + 0.2 * (f_c - f_meas[2]) - 10.0 * obs[17]) / 200.0])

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
    """Truncation at the duration, termination on a NaN command, a replaced reward, and the
    module path's id still made."""
    env = gymnasium.make("ddarm.integrations.gym:ddarm/Force-v0", scenario=SCENARIO,
                         overrides={"duration_s": 0.05})  # fmt: skip
    env.reset(seed=0)
    for k in range(15):
        _, _, terminated, truncated, _ = env.step(np.array([0.0, 0.0, -0.025]))
        assert not terminated and truncated == (k == 14)
    env = DdarmForceEnv(SCENARIO, SHORT, reward=lambda obs, ref: 1.0, max_force_N=100.0)
    assert env.action_scale.high[2] == 100.0
    env.reset(seed=0)
    _, r, terminated, _, _ = env.step(np.array([0.0, 0.0, -0.05]))
    assert r == 1.0  # a replaced reward
    _, r, terminated, _, info = env.step(np.array([0.0, 0.0, np.nan]))
    assert terminated and "non-finite" in info["error"] and r == -100.0


def test_the_slide_rewards_the_held_force_and_the_path_and_ends_off_it():
    """Holding 20 N with the path's offsets at zero, the tool slides within 2 N of it and
    trails the path by the friction over the PD's stiffness, μ F_n / K_p = 0.3 · 20 / 2000 =
    3 mm; the reward is minus the force error per 10 N and the distance per centimetre;
    driving the tool off the path ends the episode with the worst reward for every tick left."""
    env = DdarmSlideEnv(overrides={"duration_s": 1.5})
    env.reset(seed=0)
    hold = np.array([0.0, 0.0, -0.4])  # 20 N down
    for _ in range(300):
        _, r, terminated, truncated, info = env.step(hold)
        assert not (terminated or truncated)
    assert abs(info["normal_force_N"] - 20.0) < 2.0
    assert info["path_error_m"] == pytest.approx(0.3 * 20 / 2000, abs=5e-4)
    assert r == pytest.approx(-info["path_error_m"] / 0.01 - abs(info["normal_force_N"] - 20) / 10)
    env = DdarmSlideEnv(overrides={"duration_s": 1.5}, action="wrench",
                        params=SlideParams(max_path_error_m=0.005))  # fmt: skip
    env.reset(seed=0)
    k = 0
    for k in range(300):  # noqa: B007 - the tick it ends at
        _, r, terminated, _, info = env.step(np.array([0.0, 1.0, -0.4, 0, 0, 0]))
        if terminated:
            break
    assert terminated and info["off_path"] and info["path_error_m"] > 0.005
    assert r == pytest.approx(-(50 / 10 + 0.005 / 0.01) * (450 - k))


def test_the_insertion_draws_a_seeded_start_and_succeeds_when_pushed_in():
    """Each reset draws the misalignment from its seed within 2 mm (the same seed, the same
    start); pushing down at 10 N with the scenario's 50 N/m lateral PD the chamfer guides the
    peg in: terminated at 20 mm with ``is_success``, the return ≈ the 30 mm of progress plus
    the bonus; a misalignment beyond the scenario's limit is refused by name."""
    env = DdarmInsertEnv()
    starts = {}
    for seed in (0, 1, 0):
        obs, info = env.reset(seed=seed)
        dx, dy = info["misalignment_m"]
        assert np.hypot(dx, dy) <= 0.002
        assert obs[12:14] == pytest.approx(env.hole_top_world_m[:2] + np.array([dx, dy]), abs=1e-4)
        starts.setdefault(seed, []).append((dx, dy))
    assert starts[0][0] == starts[0][1] != starts[1][0]
    total, info = 0.0, {}
    for _ in range(300):
        _, r, terminated, truncated, info = env.step(np.array([0.0, 0.0, -1.0 / 3.0]))
        total += r
        if terminated or truncated:
            break
    assert terminated and info["is_success"] and info["depth_m"] >= 0.020
    assert 50 + 25 < total < 50 + 32  # 1 per mm from 10 mm above, less the force penalty
    with pytest.raises(ScenarioError, match=r"start\.misalignment_m"):
        env.sim.set_start(misalignment_m=(0.03, 0.0))


def test_an_async_vector_of_insertions_steps_and_closes():
    """``gymnasium.make_vec`` with two asynchronous workers resets with seeds, steps with a
    batch of actions and closes."""
    envs = gymnasium.make_vec("ddarm/Insert-v0", num_envs=2, vectorization_mode="async")
    try:
        obs, info = envs.reset(seed=[0, 1])
        assert obs.shape == (2, OBSERVATION_SIZE)
        assert not np.array_equal(obs[0], obs[1])  # two misalignments
        assert np.ptp(info["misalignment_m"], axis=0).any()
        for _ in range(5):
            obs, r, terminated, truncated, _ = envs.step(np.tile([0.0, 0.0, -0.3], (2, 1)))
        assert obs.shape == (2, OBSERVATION_SIZE) and r.shape == (2,)
        assert not terminated.any() and not truncated.any()
    finally:
        envs.close()
    assert ddarm.__version__
