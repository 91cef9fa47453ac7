"""Agents on LorentzPendulumEccentric-v0: the shipped PPO agents load by name, the trainer, the benchmark's adapter."""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from _benchmark_scripts import load_benchmark

import lorentz_gym
from lorentz_gym import ECCENTRIC_DISCRETE_ENV_ID, ECCENTRIC_ENV_ID, SatelliteParams
from lorentz_gym.eccentric import ECC_OBS_DIM, EccentricConfig

pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from agents import make_policy  # noqa: E402
from agents.learned import TRAINED_DIR, trained_paths  # noqa: E402

ACTION_TYPES = ["continuous", "discrete"]


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_make_policy_loads_the_shipped_eccentric_agents(action_type):
    env_id = ECCENTRIC_ENV_ID if action_type == "continuous" else ECCENTRIC_DISCRETE_ENV_ID
    env = gym.make(env_id)
    paths = trained_paths("ppo", action_type, TRAINED_DIR, family="eccentric")
    manifest = json.loads(paths["manifest"].read_text())
    assert manifest["env_id"] == ECCENTRIC_ENV_ID and manifest["observation_shape"] == [ECC_OBS_DIM]
    assert manifest["hyperparams_key"] == env_id and manifest["final_eval"]["n_episodes"] >= 200
    policy = make_policy("ppo", env)
    assert policy.manifest["files"]["model"]["path"] == paths["model"].name
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert env.action_space.contains(np.asarray(action, dtype=env.action_space.dtype).reshape(env.action_space.shape))
    # the vector env, the SB3 adapter and a bare EccentricConfig pick the same agent
    venv = gym.make_vec(ECCENTRIC_ENV_ID, num_envs=3, action_type=action_type)
    batch, _ = venv.reset(seed=1)
    sb3 = lorentz_gym.make_sb3_eccentric_vec_env(3, seed=1, action_type=action_type)
    config = EccentricConfig.from_kwargs(action_type=action_type)
    for other in (venv, sb3, config):
        np.testing.assert_array_equal(make_policy("ppo", other).predict(batch)[0], policy.predict(batch)[0])
    # LorentzPendulum-v0 still gets its own agent (8 observation entries)
    v0_policy = make_policy("ppo", gym.make("LorentzPendulum-v0", action_type=action_type))
    assert v0_policy.manifest["observation_shape"] == [8]


def test_missing_eccentric_agent_names_the_trainer(tmp_path):
    with pytest.raises(FileNotFoundError, match="benchmarks/eccentric_train.py"):
        make_policy("ppo", gym.make(ECCENTRIC_ENV_ID), directory=tmp_path)


def test_v0_agent_in_an_eccentric_slot_is_refused(tmp_path):
    # a v0 agent (8 observation entries) copied under the eccentric name is refused, not silently run
    src = trained_paths("ppo", "continuous")
    dst = trained_paths("ppo", "continuous", tmp_path, family="eccentric")
    manifest = json.loads(src["manifest"].read_text())
    for role, key in (("model", "model"), ("vecnormalize", "vecnormalize")):
        dst[key].write_bytes(src[key].read_bytes())
        manifest["files"][role]["path"] = dst[key].name
    dst["manifest"].write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match="observation_shape"):
        make_policy("ppo", gym.make(ECCENTRIC_ENV_ID), directory=tmp_path)


def test_eccentric_trainer_writes_a_loadable_agent(tmp_path):
    train = load_benchmark("eccentric_train")
    hp = ("n_envs=4", "n_steps=16", "batch_size=32", "n_epochs=1")
    manifest = train.train_eccentric(
        "discrete",
        timesteps=128,
        seed=3,
        eccentricity=0.02,
        out_dir=tmp_path / "out",
        log_dir=tmp_path / "logs",
        eval_freq=64,
        n_eval_episodes=2,
        n_final_episodes=2,
        progress_bar=False,
        command="test",
        overrides=hp,
    )
    assert manifest["env_kwargs"] == {"action_type": "discrete", "eccentricity": 0.02}
    assert manifest["hyperparams_overrides"] == list(hp) and manifest["n_envs"] == 4
    assert manifest["timesteps_trained"] >= 128 and len(manifest["periodic_eval"]) >= 2
    assert manifest["numpy_vs_sb3_action_difference"] <= 0.02
    env = gym.make(ECCENTRIC_DISCRETE_ENV_ID, eccentricity=0.02)
    policy = make_policy("ppo", env, directory=tmp_path / "out")
    obs, _ = env.reset(seed=0)
    assert env.action_space.contains(int(policy.predict(obs)[0]))
    with pytest.raises(ValueError, match="eccentricity"):
        train.train_eccentric("continuous", timesteps=16, eccentricity=1.0, out_dir=tmp_path / "bad")


def test_trainer_cli_bad_input_is_one_line_exit_2(capsys):
    train = load_benchmark("eccentric_train")
    assert train.main(["--action-type", "continuous", "--eccentricity", "-0.5", "--out", "/nonexistent/x"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "eccentricity" in err


@pytest.mark.parametrize("feedforward", [False, True])
@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_local_energy_adapter_is_the_circle_policy_on_the_physical_circle(action_type, feedforward):
    # e = 0 with the physical v_rel: R(nu) = R, v_t = v_rel, no forcing, so the adapter changes nothing
    bench = load_benchmark("eccentric")
    ecc = EccentricConfig.from_kwargs(eccentricity=0.0, action_type=action_type, params=SatelliteParams.physical())
    base = make_policy("energy-switching", ecc.env)
    orbit = ecc.consts().orbit
    adapter = bench.LocalEnergyAdapter(make_policy("energy-switching", ecc.env), ecc.env, orbit, feedforward)
    venv = gym.make_vec(ECCENTRIC_ENV_ID, num_envs=16, **ecc.to_kwargs())
    obs, _ = venv.reset(seed=5)
    state_a = state_b = None
    for k in range(60):
        start = np.full(16, k == 0)
        a, state_a = adapter.predict(obs, state_a, start)
        b, state_b = base.predict(obs[:, :8], state_b, start)
        if action_type == "continuous":
            # the ratios are 1 to rounding; the braking arc's one-step prediction can turn that into a few float32 ulps
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-6)
        else:
            np.testing.assert_array_equal(a, b)
        obs = venv.step(b)[0]


def test_local_energy_adapter_rescales_off_the_circle():
    # at e = 0.1: R(nu) / R_p is (r_p / r)^3, the along-track speed ratio is above 1 at perigee, below at apogee
    bench = load_benchmark("eccentric")
    ecc = EccentricConfig.from_kwargs(eccentricity=0.1)
    adapter = bench.LocalEnergyAdapter(make_policy("energy-switching", ecc.env), ecc.env, ecc.consts().orbit)
    r_ratio, v_ratio = adapter._local(np.array([1.0, -1.0]))  # perigee, apogee
    np.testing.assert_allclose(r_ratio, [1.0, (0.9 / 1.1) ** 3], rtol=1e-12)
    assert v_ratio[1] < 1.0 < v_ratio[0]  # slower than the circle at apogee, faster at perigee


def test_benchmark_rows_and_files(tmp_path):
    bench = load_benchmark("eccentric")
    out = tmp_path / "ecc"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert bench.main(["--n", "3", "--eccentricities", "0.1", "--policies", "energy-switching", "ppo-eccentric",
                           "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    data = json.loads(out.with_suffix(".json").read_text())
    rows = data["rows"]
    assert len(rows) == 4 and {r["policy"] for r in rows} == {"energy-switching", "ppo-eccentric"}
    for r in rows:
        assert r["n_episodes"] == 3 and r["eccentricity"] == 0.1 and r["seed"] == bench.BENCH_SEED
        low, high = r["success_ci95"]
        assert 0.0 <= low <= r["success_rate"] <= high <= 1.0 and r["successes"] == round(3 * r["success_rate"])
    md = out.with_suffix(".md").read_text()
    assert "| energy-switching | continuous |" in md and "e = 0.1" in md
    assert bench.wilson_interval(0, 10)[0] == 0.0 and bench.wilson_interval(10, 10)[1] == 1.0
    with pytest.raises(SystemExit):
        bench.main(["--eccentricities", "1.2", "--out", str(out)])


def test_feedforward_cancels_the_forcing():
    # where the Lorentz torque has authority, the adapter's alpha makes the eccentric torques the circle's
    from lorentz_gym.orbit import pitch_rates_from_sincos

    bench = load_benchmark("eccentric")
    ecc = EccentricConfig.from_kwargs(eccentricity=0.1, alpha_max=50.0)
    orbit = ecc.consts().orbit
    adapter = bench.LocalEnergyAdapter(None, ecc.env, orbit, feedforward=True)
    rng = np.random.default_rng(2)
    theta, nu, alpha_c = rng.uniform(0.4, 2.7, 50), rng.uniform(0, 2 * np.pi, 50), rng.uniform(-2, 2, 50)
    alpha = adapter._cancel_forcing(alpha_c, theta, np.cos(nu), np.sin(nu), np.full(50, np.nan))
    assert np.all(np.isfinite(alpha))
    accel, _ = pitch_rates_from_sincos(np.sin(theta), np.cos(theta), np.sin(nu), np.cos(nu), alpha, orbit)
    r = orbit.p / (1 + orbit.e * np.cos(nu))
    circle = -(orbit.mu / r**3) * 1.5 * (np.sin(2 * theta) + alpha_c * np.sin(theta))
    np.testing.assert_allclose(accel, circle, rtol=1e-9, atol=1e-12 * ecc.env.R)
