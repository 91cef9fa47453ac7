"""The training-start curriculum (agents.curriculum): near-rest re-resets, pole targets, its YAML key, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from _cli_smoke import tiny_train_argv  # noqa: E402
from stable_baselines3.common.vec_env import VecMonitor  # noqa: E402

from agents.curriculum import RestStartCurriculum, wrapper_spec, wrapper_specs  # noqa: E402
from agents.learned_hparams import prepare_hyperparams  # noqa: E402
from lorentz_gym import make_sb3_vec_env  # noqa: E402

SPEC = "agents.curriculum.RestStartCurriculum"


def _venv(n: int, seed: int = 0, **kwargs):
    return VecMonitor(make_sb3_vec_env(n, seed=seed, backend="reference", **kwargs))


def _near_rest(venv: RestStartCurriculum) -> np.ndarray:
    """Per env: is its state inside the curriculum's window (theta near 0 or pi, small rate)?"""
    th = np.asarray(venv.get_attr("theta"))
    w = np.asarray(venv.get_attr("theta_dot")) / venv.omega0
    off = np.minimum(np.abs(np.angle(np.exp(1j * th))), np.abs(np.angle(np.exp(1j * (th - math.pi)))))
    return (off <= venv.max_angle + 1e-12) & (np.abs(w) <= venv.max_rate + 1e-12)


def test_fraction_one_puts_every_start_near_rest_and_obs_match_the_state():
    v = RestStartCurriculum(_venv(32), fraction=1.0, max_angle=0.2, max_rate=0.1, seed=5)
    obs = v.reset()
    assert _near_rest(v).all() and v.n_rest_starts == 32
    th = np.asarray(v.get_attr("theta"))
    np.testing.assert_allclose(obs[:, 0], np.cos(th), atol=1e-6)
    np.testing.assert_allclose(obs[:, 1], np.sin(th), atol=1e-6)
    # both stable attitudes are drawn, and the targets stay the env's own uniform draw (not all equal)
    assert (np.abs(np.cos(th)) > 0.9).all() and (np.cos(th) > 0).any() and (np.cos(th) < 0).any()
    assert np.unique(np.round(v.get_attr("target"), 6)).size > 1


def test_fraction_zero_is_the_unwrapped_env():
    a, b = RestStartCurriculum(_venv(8, seed=3), fraction=0.0, seed=1), _venv(8, seed=3)
    np.testing.assert_array_equal(a.reset(), b.reset())
    act = np.full((8, 1), 0.3, dtype=np.float32)
    for _ in range(5):
        oa, ra, da, _ = a.step(act)
        ob, rb, db, _ = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
    assert a.n_rest_starts == 0


def test_ended_episodes_are_re_reset_and_keep_their_terminal_observation():
    v = RestStartCurriculum(_venv(16, max_episode_steps=3), fraction=1.0, seed=2)
    v.reset()
    act = np.zeros((16, 1), dtype=np.float32)
    for _ in range(2):
        v.step(act)
    before = np.asarray(v.get_attr("theta")).copy()
    obs, _, dones, infos = v.step(act)  # the third step ends every episode (time limit)
    assert dones.all() and v.n_rest_starts == 32
    assert all("terminal_observation" in info for info in infos)
    terminal = np.stack([info["terminal_observation"] for info in infos])
    # the ended episode's last observation (one 30 s step after `before`), not the new start
    np.testing.assert_allclose(terminal[:, 0], np.cos(before), atol=0.05)
    assert not np.allclose(terminal, obs)
    assert _near_rest(v).all()
    assert (np.asarray(v.get_attr("elapsed_steps")) == 0).all()
    th = np.asarray(v.get_attr("theta"))
    np.testing.assert_allclose(obs[:, 0], np.cos(th), atol=1e-6)


def test_a_fraction_re_resets_about_that_share():
    v = RestStartCurriculum(_venv(400), fraction=0.25, seed=0)
    v.reset()
    assert 60 <= v.n_rest_starts <= 140  # binomial(400, 0.25): mean 100, sd 8.7
    assert _near_rest(v).sum() >= v.n_rest_starts


def _pole_offset(angle: np.ndarray) -> np.ndarray:
    """Distance (rad) of each angle from the nearer of 0 and pi."""
    return np.minimum(np.abs(np.angle(np.exp(1j * angle))), np.abs(np.angle(np.exp(1j * (angle - math.pi)))))


def test_target_fraction_one_puts_every_target_next_to_0_or_pi_and_obs_show_it():
    v = RestStartCurriculum(_venv(64), fraction=0.0, target_fraction=1.0, target_window=0.05, seed=4)
    obs = v.reset()
    target = np.asarray(v.get_attr("target"))
    assert v.n_pole_targets == 64 and v.n_rest_starts == 0
    assert (_pole_offset(target) <= 0.05 + 1e-12).all()
    assert (np.cos(target) > 0).any() and (np.cos(target) < 0).any()  # both poles
    np.testing.assert_allclose(obs[:, 3], np.cos(target), atol=1e-6)
    np.testing.assert_allclose(obs[:, 4], np.sin(target), atol=1e-6)
    # the starts stay the env's own draw (theta uniform): not all near rest
    assert not _near_rest(v).all()


def test_target_and_rest_curricula_combine_on_one_episode():
    v = RestStartCurriculum(_venv(32), fraction=1.0, target_fraction=1.0, target_window=0.1, seed=6)
    v.reset()
    assert _near_rest(v).all() and (_pole_offset(np.asarray(v.get_attr("target"))) <= 0.1 + 1e-12).all()
    assert v.n_rest_starts == 32 and v.n_pole_targets == 32


def test_a_target_fraction_re_targets_about_that_share_also_after_autoreset():
    v = RestStartCurriculum(_venv(400, max_episode_steps=2), fraction=0.25, target_fraction=0.2, seed=1)
    v.reset()
    assert 50 <= v.n_pole_targets <= 110  # binomial(400, 0.2): mean 80, sd 8
    act = np.zeros((400, 1), dtype=np.float32)
    v.step(act)
    v.step(act)  # every episode ends and is auto-reset: a second round of draws
    assert 110 <= v.n_pole_targets <= 210
    # under the env's own uniform target ~6 % fall within 0.1 rad of a pole; with the curriculum ~25 %
    near = (_pole_offset(np.asarray(v.get_attr("target"))) <= 0.1 + 1e-12).mean()
    assert 0.15 <= near <= 0.36


def test_target_fraction_zero_draws_what_the_rest_curriculum_alone_drew():
    a = RestStartCurriculum(_venv(64, seed=2, max_episode_steps=2), fraction=0.3, seed=9)
    b = RestStartCurriculum(_venv(64, seed=2, max_episode_steps=2), fraction=0.3, seed=9, target_fraction=0.0)
    np.testing.assert_array_equal(a.reset(), b.reset())
    act = np.full((64, 1), -0.5, dtype=np.float32)
    for _ in range(4):
        np.testing.assert_array_equal(a.step(act)[0], b.step(act)[0])
    assert a.n_rest_starts == b.n_rest_starts > 0 and b.n_pole_targets == 0


def test_tiny_starts_scale_the_rest_window_log_uniformly():
    v = RestStartCurriculum(_venv(400), fraction=1.0, tiny_fraction=1.0, tiny_min_scale=0.01, seed=3)
    v.reset()
    assert v.n_rest_starts == v.n_tiny_starts == 400 and _near_rest(v).all()
    th = np.asarray(v.get_attr("theta"))
    off = np.abs(np.angle(np.exp(1j * th * 2.0))) / 2.0  # distance to the nearer of 0 and pi, rad
    w = np.abs(np.asarray(v.get_attr("theta_dot")) / v.omega0)
    # offset = s u max_angle, s log-uniform in [0.01, 1], u uniform in [-1, 1]:
    # P(|offset| <= 0.1 max_angle) = 1/2 + (1/2) 0.1 (10 - 1) / ln 10 = 0.695 (uniform draw: 0.1)
    assert 0.6 <= np.mean(off <= 0.1 * v.max_angle) <= 0.79
    assert off.min() < 0.01 * v.max_angle and w.min() < 0.01 * v.max_rate
    assert np.mean((off <= 0.01) & (w <= 0.01)) > 0.02  # the standard suite's near-rest class
    half = RestStartCurriculum(_venv(400), fraction=1.0, tiny_fraction=0.5, seed=3)
    half.reset()
    assert 140 <= half.n_tiny_starts <= 260


def test_fast_starts_spin_within_their_window_and_never_replace_a_rest_start():
    v = RestStartCurriculum(_venv(300), fraction=0.0, fast_fraction=1.0, fast_min_rate=3.0, fast_max_rate=5.0, seed=8)
    obs = v.reset()
    w = np.asarray(v.get_attr("theta_dot")) / v.omega0
    assert v.n_fast_starts == 300 and ((np.abs(w) >= 3.0) & (np.abs(w) <= 5.0)).all()
    assert (w > 0).any() and (w < 0).any()
    np.testing.assert_allclose(obs[:, 2], w, rtol=1e-5)  # the observed rate is the state's
    mixed = RestStartCurriculum(_venv(400), fraction=0.5, fast_fraction=1.0, seed=8)
    mixed.reset()
    w = np.abs(np.asarray(mixed.get_attr("theta_dot")) / mixed.omega0)
    assert mixed.n_rest_starts + mixed.n_fast_starts == 400
    assert np.sum(w >= 2.0) == mixed.n_fast_starts and np.sum(_near_rest(mixed)) == mixed.n_rest_starts


def test_tiny_and_fast_at_zero_draw_what_round_7_drew():
    kw = {"fraction": 0.3, "target_fraction": 0.4, "seed": 9}
    a = RestStartCurriculum(_venv(64, seed=2, max_episode_steps=2), **kw)
    b = RestStartCurriculum(_venv(64, seed=2, max_episode_steps=2), tiny_fraction=0.0, fast_fraction=0.0, **kw)
    np.testing.assert_array_equal(a.reset(), b.reset())
    act = np.full((64, 1), -0.5, dtype=np.float32)
    for _ in range(4):
        np.testing.assert_array_equal(a.step(act)[0], b.step(act)[0])
    assert b.n_tiny_starts == b.n_fast_starts == 0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"fraction": 1.5}, "fraction"),
        ({"fraction": float("nan")}, "fraction"),
        ({"max_angle": 0.0}, "max_angle"),
        ({"max_angle": 2.0}, "max_angle"),
        ({"max_rate": -0.1}, "max_rate"),
        ({"omega0": 0.0}, "omega0"),
        ({"target_fraction": -0.1}, "target_fraction"),
        ({"target_fraction": float("inf")}, "target_fraction"),
        ({"target_window": 0.0}, "target_window"),
        ({"target_window": 1.6}, "target_window"),
        ({"tiny_fraction": 1.5}, "tiny_fraction"),
        ({"tiny_min_scale": 0.0}, "tiny_min_scale"),
        ({"fast_fraction": -0.2}, "fast_fraction"),
        ({"fast_max_rate": 6.0}, "fast_max_rate"),  # the env's tumbling limit: every such start would end at once
        ({"fast_min_rate": 5.8}, "fast_min_rate"),  # above fast_max_rate
        ({"fast_min_rate": 0.0}, "fast_min_rate"),
    ],
)
def test_bad_arguments_name_the_parameter(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RestStartCurriculum(_venv(2), **kwargs)


def test_yaml_key_is_the_zoo_vec_env_wrapper_and_only_the_curriculum_is_allowed():
    raw = {"n_timesteps": 10, "n_envs": 4, "vec_env_wrapper": [{SPEC: {"fraction": 0.3}}]}
    settings, kwargs = prepare_hyperparams(raw)
    assert settings["vec_env_wrapper"] == ((SPEC, {"fraction": 0.3}),) and "vec_env_wrapper" not in kwargs
    pole = {"fraction": 0.25, "target_fraction": 0.2, "target_window": 0.1, "fast_fraction": 0.15, "tiny_fraction": 0.3}
    assert prepare_hyperparams({"n_timesteps": 10, "vec_env_wrapper": [{SPEC: pole}]})[0]["vec_env_wrapper"] == (
        (SPEC, pole),
    )
    assert prepare_hyperparams({"n_timesteps": 10})[0]["vec_env_wrapper"] is None
    assert wrapper_spec(SPEC) == (SPEC, {})
    with pytest.raises(ValueError, match="must be one of"):
        wrapper_spec("os.system")
    with pytest.raises(ValueError, match="unknown argument"):
        wrapper_spec({SPEC: {"seed": 3}})
    with pytest.raises(ValueError, match="one wrapper per entry"):
        wrapper_spec([SPEC, SPEC])
    shaping = "agents.shaping.EscapeShaping"
    assert wrapper_specs([SPEC, {shaping: {"weight": 0.5}}]) == ((SPEC, {}), (shaping, {"weight": 0.5}))
    with pytest.raises(ValueError, match="at most once"):
        wrapper_specs([SPEC, SPEC])
    with pytest.raises(ValueError, match="must be the last"):
        wrapper_specs([shaping, SPEC])
    with pytest.raises(ValueError, match="unknown argument"):
        wrapper_specs([{shaping: {"gamma": 0.9}}])  # the algorithm's gamma, not the file's
    with pytest.raises(ValueError, match="empty"):
        wrapper_specs([])


def test_training_with_the_curriculum_through_the_cli(tmp_path):
    from agents.cli import main

    out = tmp_path / "out"
    argv = tiny_train_argv(out, "continuous", f"[{{{SPEC}: {{fraction: 0.5}}}}]")
    assert main(argv) == 0
    manifest = json.loads((out / "ppo-continuous.manifest.json").read_text())
    assert f"{SPEC}(fraction=0.5)" in manifest["vec_env"]
    assert manifest["hyperparams"]["vec_env_wrapper"] == [{SPEC: {"fraction": 0.5}}]
