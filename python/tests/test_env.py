"""lfsim.FollowEnv against the contract gymnasium.utils.env_checker.check_env checks: the
spaces' types, reset -> (obs, info) and step -> (obs, reward, terminated, truncated, info)
with obs in observation_space, the same observations for the same seed, no step before reset."""

import math

import numpy as np
import pytest

import lfsim

SCENE = {"camera.width": 160, "camera.height": 120, "controller.source": "oracle"}


def make_env(duration=1.0):
    return lfsim.FollowEnv(lfsim.Scene.default(overrides=SCENE), duration=duration)


def test_spaces_describe_the_image_and_the_command():
    env = make_env()
    c = env.scene.controller
    obs_space, act_space = env.observation_space, env.action_space
    assert obs_space.shape == (120, 160, 3) and obs_space.dtype == np.uint8
    assert np.all(obs_space.low == 0) and np.all(obs_space.high == 255)
    assert act_space.shape == (2,) and act_space.dtype == np.float32
    np.testing.assert_allclose(act_space.low, [-c["max_reverse_v"], -c["max_omega"]], rtol=1e-6)
    np.testing.assert_allclose(act_space.high, [c["max_v"], c["max_omega"]], rtol=1e-6)
    act_space.seed(4)
    for _ in range(20):
        a = act_space.sample()
        assert a.dtype == np.float32 and a in act_space
    assert np.array([10.0, 0.0], dtype=np.float32) not in act_space


def test_reset_and_step_return_gymnasiums_tuples():
    env = make_env()
    obs, info = env.reset(seed=3)
    assert isinstance(obs, np.ndarray) and obs in env.observation_space
    assert isinstance(info, dict) and info["frame"] == 0
    assert obs.flags.writeable  # a copy, the agent's to keep
    result = env.step(np.array([0.2, 0.1], dtype=np.float32))
    assert len(result) == 5
    obs, reward, terminated, truncated, info = result
    assert isinstance(obs, np.ndarray) and obs in env.observation_space
    assert isinstance(reward, float) and isinstance(terminated, bool) and isinstance(truncated, bool)
    assert isinstance(info, dict) and info["frame"] == 1
    # The documented reward, from the ground truth in info.
    x, y = info["truth"]["p_follower"]
    rho_star = env.scene.controller["desired_range_m"]
    assert reward == pytest.approx(-abs(math.hypot(x, y) - rho_star) / rho_star - abs(math.atan2(-x, y)))


def test_same_seed_same_episode():
    def episode(env, seed):
        obs, _ = env.reset(seed=seed)
        frames, rewards = [obs.copy()], []
        for k in range(6):
            obs, r, _, _, _ = env.step([0.1 * k, -0.2])
            frames.append(obs.copy())
            rewards.append(r)
        return frames, rewards

    a = episode(make_env(), 5)
    env = make_env()
    b = episode(env, 5)
    c = episode(env, 5)  # reset with the same seed on a used env
    for other in (b, c):
        assert all(np.array_equal(p, q) for p, q in zip(a[0], other[0]))
        assert a[1] == other[1]
    d = episode(env, 6)
    assert not all(np.array_equal(p, q) for p, q in zip(a[0], d[0]))


def test_step_before_reset_and_bad_actions_are_refused():
    env = make_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.0, 0.0])
    env.reset(seed=1)
    for bad in ([0.0], [np.nan, 0.0], "fast"):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"speed": 2})


def test_the_scenes_end_truncates():
    env = make_env(duration=0.2)  # frames at 0, 1/30 .. 6/30 s: 6 steps
    env.reset(seed=1)
    steps, truncated = 0, False
    while not truncated:
        obs, reward, terminated, truncated, _ = env.step([0.0, 0.0])
        steps += 1
        assert steps < 20
    assert reward == 0.0 and not terminated
    assert 5 <= steps <= 7


def test_losing_the_leader_terminates():
    scene = lfsim.Scene.default(overrides=dict(SCENE, **{"controller.lost_after_s": 0.2}))
    env = lfsim.FollowEnv(scene, duration=5.0)
    env.reset(seed=1)
    for _ in range(120):  # turn away on the spot until the leader is out of view for 0.2 s
        _, _, terminated, truncated, info = env.step([0.0, 2.5])
        if terminated or truncated:
            break
    assert terminated and not info["labels"]["visible"]


def test_gymnasium_check_env():
    gymnasium = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env
    check_env(make_env(), skip_render_check=True)
    assert "lfsim/Follow-v0" in gymnasium.registry
