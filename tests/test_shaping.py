"""The training-only escape shaping (agents.shaping): its potential, the telescoping term, episode ends, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from _cli_smoke import tiny_train_argv  # noqa: E402
from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from agents.curriculum import RestStartCurriculum, apply_wrapper, wrapper_specs  # noqa: E402
from agents.shaping import EscapeShaping, escape_potential  # noqa: E402
from lorentz_gym import make_sb3_vec_env  # noqa: E402
from lorentz_gym.config import EnvConfig  # noqa: E402
from lorentz_gym.task import observation_components  # noqa: E402

CFG = EnvConfig.from_kwargs()
SHAPING = "agents.shaping.EscapeShaping"


def _obs(theta, rate, target) -> np.ndarray:
    """Raw observations of states (theta rad, rate in omega0, target rad), arrays of one shape."""
    th, w, t = np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, dtype=np.float64)) for x in (theta, rate, target)))
    parts = observation_components(th, w * CFG.omega0, t, CFG.R, CFG.omega0, CFG.max_rate)
    return np.stack(parts, axis=-1)


def _venv(n: int, seed: int = 0, **kwargs):
    return VecMonitor(make_sb3_vec_env(n, seed=seed, backend="reference", **kwargs))


def test_potential_is_logarithmic_in_the_swing_near_rest_and_zero_elsewhere():
    far = 2.0  # a target far from both poles
    phi = escape_potential(_obs([0.001, 0.01, 0.1, math.pi + 0.01], 0.0, far))
    # a = sin^2(theta) ~ theta^2: each factor 10 in the angle is ln(100) of potential (floor 1e-6 aside)
    assert phi[0] < phi[1] < phi[2] < 0.0
    np.testing.assert_allclose(phi[2] - phi[1], math.log((0.1**2 + 1e-6) / (0.01**2 + 1e-6)), rtol=1e-3)
    np.testing.assert_allclose(phi[3], phi[1], rtol=1e-6)  # the same swing by pi
    # large swings, spins and tumbling states: 0
    assert (escape_potential(_obs([0.3, 1.5, 0.0, 3.0], [0.0, 0.0, 3.0, 6.5], far)) == 0.0).all()
    # a rate counts like an angle: (rate^2 / 2) = sin^2(theta)
    np.testing.assert_allclose(escape_potential(_obs(0.0, math.sqrt(2) * 0.01, far)), phi[1], rtol=1e-3)


def test_holding_a_target_at_or_next_to_the_near_pole_is_not_penalized():
    # target at the pole the state is next to: weight g = 0
    assert (escape_potential(_obs([0.0, 0.01, math.pi + 0.01], 0.0, [0.0, 0.05, math.pi])) == 0.0).all()
    # ramps with the target's distance from that pole (smoothstep from 0.1 to 0.3 rad)
    g = escape_potential(_obs(0.01, 0.0, [0.1, 0.2, 0.3, 0.5])) / escape_potential(_obs(0.01, 0.0, 2.0))
    np.testing.assert_allclose(g, [0.0, 0.5, 1.0, 1.0], atol=1e-9)
    # from near theta = pi the far pole's target (0) is far: penalized
    assert escape_potential(_obs(math.pi + 0.01, 0.0, 0.0))[0] < -5.0


def test_potential_is_continuous_where_the_nearest_pole_changes():
    th = np.array([math.pi / 2 - 1e-9, math.pi / 2 + 1e-9])
    for target in (0.0, 0.2, 1.0, math.pi):
        np.testing.assert_array_equal(escape_potential(_obs(th, 0.0, target)), [0.0, 0.0])


def test_the_wrapper_adds_gamma_phi_next_minus_phi_and_handles_episode_ends():
    gamma, weight = 0.995, 2.0
    base = RestStartCurriculum(_venv(32, max_episode_steps=3), fraction=1.0, max_angle=0.05, max_rate=0.05, seed=1)
    ref = RestStartCurriculum(_venv(32, max_episode_steps=3), fraction=1.0, max_angle=0.05, max_rate=0.05, seed=1)
    v = EscapeShaping(base, gamma=gamma, weight=weight)
    obs, obs_ref = v.reset(), ref.reset()
    np.testing.assert_array_equal(obs, obs_ref)
    act = np.full((32, 1), -1.0, dtype=np.float32)  # alpha = -3: the destabilizing charge near theta = 0
    total = 0.0
    for step in range(3):
        prev = escape_potential(obs)
        obs, rew, dones, infos = v.step(act)
        obs_ref, rew_ref, _, infos_ref = ref.step(act)
        np.testing.assert_array_equal(obs, obs_ref)
        nxt = np.array(obs, dtype=np.float64)
        if step == 2:  # the time limit ends every episode: s' is the terminal observation
            assert dones.all()
            nxt = np.stack([info["terminal_observation"] for info in infos])
        np.testing.assert_allclose(rew - rew_ref, weight * (gamma * escape_potential(nxt) - prev), rtol=1e-5, atol=1e-5)
        total += float((rew - rew_ref).sum())
    np.testing.assert_allclose(v.shaping_sum, total, rtol=1e-4)
    # near theta = 0 the destabilizing charge grows the swing: positive shaping on the starts near 0
    assert total > 0.0
    # after the ends, the potential is that of the new starts (re-reset by the curriculum underneath)
    np.testing.assert_array_equal(v._phi, escape_potential(obs))


def test_weight_zero_is_the_unshaped_env():
    a, b = EscapeShaping(_venv(8, seed=3), gamma=0.99, weight=0.0), _venv(8, seed=3)
    np.testing.assert_array_equal(a.reset(), b.reset())
    act = np.full((8, 1), 0.3, dtype=np.float32)
    for _ in range(4):
        oa, ra, _, _ = a.step(act)
        ob, rb, _, _ = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)


def test_apply_wrapper_chains_and_passes_the_algorithms_gamma():
    specs = wrapper_specs([{"agents.curriculum.RestStartCurriculum": {"fraction": 0.5}}, {SHAPING: {"weight": 0.5}}])
    venv, described = apply_wrapper(_venv(4), specs, seed=0, gamma=0.97)
    assert isinstance(venv, EscapeShaping) and isinstance(venv.venv, RestStartCurriculum)
    assert venv.gamma == 0.97 and venv.weight == 0.5
    assert described == "agents.curriculum.RestStartCurriculum(fraction=0.5) + agents.shaping.EscapeShaping(weight=0.5)"
    with pytest.raises(ValueError, match="gamma"):
        apply_wrapper(_venv(4), wrapper_specs([SHAPING]), seed=0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gamma": 0.0}, "gamma"),
        ({"gamma": 1.5}, "gamma"),
        ({"weight": -1.0}, "weight"),
        ({"weight": float("nan")}, "weight"),
        ({"cap": 0.0}, "cap"),
        ({"cap": 1.0}, "cap"),
        ({"floor": 0.1}, "floor"),  # above cap
        ({"far": 2.0}, "far"),
        ({"near": 0.3}, "near"),  # not below far
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, message):
    kw = {"gamma": 0.99, **kwargs}
    with pytest.raises(ValueError, match=message):
        EscapeShaping(_venv(2), **kw)


def test_training_with_the_shaping_through_the_cli(tmp_path):
    from agents.cli import main

    out = tmp_path / "out"
    argv = tiny_train_argv(out, "continuous", f"[{{{SHAPING}: {{weight: 0.5}}}}]", extra_hp=("gamma=0.98",))
    assert main(argv) == 0
    manifest = json.loads((out / "ppo-continuous.manifest.json").read_text())
    assert f"{SHAPING}(weight=0.5)" in manifest["vec_env"]
    assert manifest["hyperparams"]["vec_env_wrapper"] == [{SHAPING: {"weight": 0.5}}]
