"""Policy input features (agents.features): the swing's size and phase, the wrapper, and an agent trained on them."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from _cli_smoke import tiny_train_argv  # noqa: E402
from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from agents.curriculum import RestStartCurriculum, apply_wrapper, observation_features, wrapper_specs  # noqa: E402
from agents.features import (  # noqa: E402
    SIZE_EPSILON,
    PolePhaseFeatures,
    feature_dim,
    pole_phase_features,
    with_features,
)
from lorentz_gym import make_sb3_vec_env  # noqa: E402
from lorentz_gym.config import EnvConfig  # noqa: E402
from lorentz_gym.task import OBS_DIM, observation_components  # noqa: E402

CFG = EnvConfig.from_kwargs()
FEATURES = "agents.features.PolePhaseFeatures"
CURRICULUM = "agents.curriculum.RestStartCurriculum"


def _obs(theta, rate, target=1.0) -> np.ndarray:
    """Raw observations of states (theta rad, rate in omega0, target rad), arrays of one shape."""
    th, w, t = np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, dtype=np.float64)) for x in (theta, rate, target)))
    parts = observation_components(th, w * CFG.omega0, t, CFG.R, CFG.omega0, CFG.max_rate)
    return np.stack(parts, axis=-1).astype(np.float32)


def _venv(n: int, seed: int = 0, **kwargs):
    return VecMonitor(make_sb3_vec_env(n, seed=seed, backend="reference", **kwargs))


def test_size_is_the_log_of_the_linear_swing_energy_and_the_phase_is_scale_free():
    # a swing of amplitude A about theta = 0 at phase psi: theta = A cos psi, rate = -sqrt(2) A sin psi
    psi = np.linspace(0.0, 2 * math.pi, 9)
    for amplitude in (0.01, 0.03, 0.1):
        f = pole_phase_features(_obs(amplitude * np.cos(psi), -math.sqrt(2) * amplitude * np.sin(psi)))
        np.testing.assert_allclose(f[:, 0], math.log(amplitude**2 + SIZE_EPSILON), atol=5e-3)
        # the phase pair is the point (cos psi, -sin psi) on the unit circle, whatever the amplitude
        shrink = amplitude / math.sqrt(amplitude**2 + SIZE_EPSILON)
        np.testing.assert_allclose(f[:, 1], np.cos(psi) * shrink, atol=5e-3)
        np.testing.assert_allclose(f[:, 2], -np.sin(psi) * shrink, atol=5e-3)
    # 0.01 rad and 0.1 rad differ by 2 ln 10 in size (a tanh net sees 0.009 in sin theta)
    small, large = pole_phase_features(_obs([0.01, 0.1], 0.0))
    assert large[0] - small[0] == pytest.approx(2 * math.log(10), rel=0.02)


def test_the_features_about_pi_mirror_those_about_zero_and_vanish_at_rest():
    near0 = pole_phase_features(_obs(0.02, 0.01))[0]
    nearpi = pole_phase_features(_obs(math.pi + 0.02, 0.01))[0]
    np.testing.assert_allclose(nearpi, [near0[0], -near0[1], near0[2]], atol=1e-5)  # sin(pi + x) = -sin x
    at_rest = pole_phase_features(_obs([0.0, math.pi], 0.0))
    np.testing.assert_allclose(at_rest[:, 0], math.log(SIZE_EPSILON), atol=1e-6)
    np.testing.assert_allclose(at_rest[:, 1:], 0.0, atol=1e-6)


def test_with_features_appends_and_keeps_the_observation():
    obs = _obs(np.linspace(0, 6, 7), np.linspace(-5, 5, 7))
    out = with_features(obs, "pole-phase")
    assert out.dtype == np.float32 and out.shape == (7, OBS_DIM + feature_dim("pole-phase"))
    np.testing.assert_array_equal(out[:, :OBS_DIM], obs)
    np.testing.assert_array_equal(with_features(obs, None), obs)
    assert feature_dim(None) == 0
    with pytest.raises(ValueError, match="observation_features must be one of"):
        with_features(obs, "polar")


def test_the_wrapper_extends_every_observation_within_its_space():
    base, ref = _venv(16, seed=2, max_episode_steps=3), _venv(16, seed=2, max_episode_steps=3)
    v = PolePhaseFeatures(base, seed=7)
    assert v.observation_space.shape == (OBS_DIM + 3,)
    obs = v.reset()
    np.testing.assert_array_equal(obs, with_features(ref.reset(), "pole-phase"))
    act = np.full((16, 1), 0.7, dtype=np.float32)
    for step in range(3):
        obs, rew, dones, infos = v.step(act)
        obs_ref, rew_ref, _, infos_ref = ref.step(act)
        np.testing.assert_array_equal(obs, with_features(obs_ref, "pole-phase"))
        np.testing.assert_array_equal(rew, rew_ref)
        assert all(v.observation_space.contains(o) for o in obs)
        if step == 2:
            assert dones.all()
            for info, info_ref in zip(infos, infos_ref, strict=True):
                np.testing.assert_array_equal(
                    info["terminal_observation"], with_features(info_ref["terminal_observation"], "pole-phase")
                )
    with pytest.raises(ValueError, match="observation shape"):
        PolePhaseFeatures(v)  # features of features


def test_specs_put_the_features_after_the_curriculum_and_name_them():
    specs = wrapper_specs([{CURRICULUM: {"fraction": 0.5}}, FEATURES])
    assert observation_features(specs) == "pole-phase"
    assert observation_features(wrapper_specs([CURRICULUM])) is None
    assert observation_features(None) is None
    venv, described = apply_wrapper(_venv(4), specs, seed=0)
    assert isinstance(venv, PolePhaseFeatures) and isinstance(venv.venv, RestStartCurriculum)
    assert described.endswith(f"{FEATURES}()")
    # the curriculum's re-reset observations pass through the features: every row is extended
    obs = venv.reset()
    np.testing.assert_array_equal(obs, with_features(obs[:, :OBS_DIM], "pole-phase"))
    with pytest.raises(ValueError, match="must come after"):
        wrapper_specs([FEATURES, CURRICULUM])


def test_an_agent_trained_with_the_features_loads_and_acts_on_raw_observations(tmp_path):
    import gymnasium as gym

    import lorentz_gym  # noqa: F401
    from agents import make_policy
    from agents.cli import main
    from agents.learned import load_learned_policy_from_files

    out = tmp_path / "out"
    argv = tiny_train_argv(out, "discrete", f"[{{{CURRICULUM}: {{fraction: 0.5}}}}, {FEATURES}]")
    assert main(argv) == 0
    manifest_path = out / "ppo-discrete.manifest.json"
    manifest = json.loads(manifest_path.read_text())
    assert manifest["observation_features"] == "pole-phase"
    assert manifest["observation_shape"] == [OBS_DIM]  # the env's: the features are the policy's
    assert manifest["numpy_vs_sb3_action_difference"] <= 0.02
    env = gym.make("LorentzPendulum-v0", action_type="discrete")
    policy = make_policy("ppo", env, directory=out)
    assert policy.observation_features == "pole-phase"
    obs, _ = env.reset(seed=3)
    assert env.action_space.contains(int(policy(obs)))
    batch = np.stack([env.reset(seed=s)[0] for s in range(5)])
    assert policy(batch).shape == (5,)
    # the numpy policy's actions are SB3's on the featured, normalized inputs
    from stable_baselines3 import PPO

    model = PPO.load(out / "ppo-discrete.zip", device="cpu")
    theirs, _ = model.predict(policy.normalize(with_features(batch, "pole-phase")), deterministic=True)
    np.testing.assert_array_equal(policy(batch), theirs)
    # a caller who names other features than the manifest's is refused
    with pytest.raises(ValueError, match="observation_features"):
        load_learned_policy_from_files(
            out / "ppo-discrete.zip", out / "ppo-discrete.vecnormalize.npz", manifest_path, observation_features="x"
        )
    # without the manifest the features must be named: the network takes 11 inputs, not 8
    with pytest.raises(ValueError, match="takes 11 inputs.*observation_features"):
        load_learned_policy_from_files(out / "ppo-discrete.zip", algo="ppo", action_type="discrete")
    bare = load_learned_policy_from_files(
        out / "ppo-discrete.zip",
        out / "ppo-discrete.vecnormalize.npz",
        algo="ppo",
        action_type="discrete",
        observation_features="pole-phase",
    )
    np.testing.assert_array_equal(bare(batch), policy(batch))
