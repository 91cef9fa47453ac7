"""agents.imitation (DP demonstrations for PPO/A2C) and the bank DP policy that gives them: settings and their
errors, the returns, the cloning loss, the teacher against the per-target DP, and a CLI run that records them."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from _cli_smoke import tiny_train_argv  # noqa: E402

from agents.imitation import (  # noqa: E402
    ImitationSettings,
    check_imitation,
    cloning_learning_rate,
    cloning_loss,
    collect_demonstrations,
    discounted_returns,
)
from agents.policies.optimal import BankOptimalPolicy, OptimalPolicy  # noqa: E402
from lorentz_gym.config import EnvConfig  # noqa: E402

N_TARGETS = 4  # the bank's four DP solves: targets 0, pi/2, pi, 3 pi/2
TINY = f"{{steps: 8, epochs: 1, batch_size: 16, aux_steps: 2, n_targets: {N_TARGETS}}}"


pytestmark = pytest.mark.usefixtures("module_dp_cache")


@pytest.fixture(scope="module")
def teacher(module_dp_cache):
    return BankOptimalPolicy(EnvConfig.from_kwargs(), N_TARGETS)


def test_settings_defaults_and_errors_name_the_setting():
    s = ImitationSettings.from_mapping({})
    assert (s.steps, s.epochs, s.aux_steps, s.n_targets, s.log_std) == (400, 20, 4, 128, -1.0)
    assert ImitationSettings.from_mapping({"log_std": None}).log_std is None
    assert ImitationSettings.from_mapping({"steps": 10}).to_json()["steps"] == 10
    for key, bad in (
        ("steps", 1),
        ("steps", 2.5),
        ("epochs", -1),
        ("batch_size", 0),
        ("aux_steps", True),
        ("n_targets", 3),
        ("learning_rate", 0.0),
        ("learning_rate", float("nan")),
        ("margin", -0.1),
        ("log_std", 5.0),
        ("clone_hold", "yes"),
        ("aux_fraction", 0.0),
        ("aux_fraction", 1.5),
    ):
        with pytest.raises(ValueError, match=f"imitation.{key}"):
            ImitationSettings.from_mapping({key: bad})
    with pytest.raises(ValueError, match="unknown setting.*known"):
        ImitationSettings.from_mapping({"stepz": 3})
    with pytest.raises(ValueError, match="mapping"):
        ImitationSettings.from_mapping([1, 2])


def test_only_ppo_and_a2c():
    for algo in ("ppo", "a2c"):
        check_imitation(algo, "continuous")
        check_imitation(algo, "discrete")
    for algo, action_type in (("sac", "continuous"), ("td3", "continuous"), ("dqn", "discrete")):
        with pytest.raises(ValueError, match="imitation trains ppo/a2c only"):
            check_imitation(algo, action_type)


def test_the_cloning_fades_out_over_its_share_of_the_run():
    whole = ImitationSettings(learning_rate=1e-3)
    assert cloning_learning_rate(whole, 0, 1000) == pytest.approx(1e-3)
    assert cloning_learning_rate(whole, 500, 1000) == pytest.approx(5e-4)
    assert cloning_learning_rate(whole, 1000, 1000) == 0.0
    early = ImitationSettings(learning_rate=1e-3, aux_fraction=0.5)
    assert cloning_learning_rate(early, 250, 1000) == pytest.approx(5e-4)
    assert cloning_learning_rate(early, 500, 1000) == 0.0 and cloning_learning_rate(early, 900, 1000) == 0.0


def test_discounted_returns_stop_at_episode_ends():
    rewards = np.array([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]])
    dones = np.array([[False, False], [True, False], [False, False]])
    g = discounted_returns(rewards, dones, 0.5)
    np.testing.assert_allclose(g[:, 0], [1 + 0.5 * 2, 2, 3])  # the episode of env 0 ends at step 1
    np.testing.assert_allclose(g[:, 1], [1 + 0.5 + 0.25, 1 + 0.5, 1])


def test_cloning_loss_is_a_hinge_at_full_charge_and_squared_error_below():
    import torch
    from stable_baselines3 import PPO

    import lorentz_gym

    model = PPO("MlpPolicy", lorentz_gym.make_sb3_vec_env(2), n_steps=8, batch_size=8, seed=0)
    policy = model.policy
    obs = torch.zeros((3, 8))
    with torch.no_grad():
        policy.action_net.weight.zero_()
        policy.action_net.bias.fill_(1.5)  # the mean is 1.5 everywhere
        full = cloning_loss(policy, obs, torch.ones((3, 1)), margin=0.3)[0]
        short = cloning_loss(policy, obs, torch.ones((3, 1)), margin=0.8)[0]
        reverse = cloning_loss(policy, obs, -torch.ones((3, 1)), margin=0.3)[0]
        partial = cloning_loss(policy, obs, torch.full((3, 1), 0.5), margin=0.3)[0]
    assert float(full) == 0.0  # past the bound by more than the margin: nothing to fit
    assert float(short) == pytest.approx(0.3**2)
    assert float(reverse) == pytest.approx((1.0 + 0.3 + 1.5) ** 2)
    assert float(partial) == pytest.approx(1.0)


def test_the_bank_policy_is_the_dp_at_bank_targets(teacher):
    cfg = EnvConfig.from_kwargs()
    dp = OptimalPolicy(cfg)
    rng = np.random.default_rng(0)
    theta, theta_dot = rng.uniform(0, 2 * np.pi, 40), rng.uniform(-2, 2, 40) * cfg.omega0
    for target in teacher.table.targets:
        t = np.full(40, target)
        # the same choices; alpha* differs by the DP key's rounding of the target to 1e-9 rad
        np.testing.assert_allclose(teacher.dp_alpha(theta, theta_dot, t), dp.dp_alpha(theta, theta_dot, t), atol=1e-8)
    # between bank targets it still acts within the action set {-alpha_max, alpha*, +alpha_max}
    t = np.full(40, 0.3)
    alpha = teacher.dp_alpha(theta, theta_dot, t)
    assert np.all(np.isin(alpha, [-3.0, 3.0]) | np.isclose(alpha, -2.0 * np.cos(0.3)))


def test_demonstrations_record_the_teacher_in_the_training_venv(teacher):
    from stable_baselines3.common.vec_env import VecNormalize

    import lorentz_gym

    venv = VecNormalize(lorentz_gym.make_sb3_vec_env(3, seed=1), gamma=0.99)
    demos = collect_demonstrations(venv, teacher, 12)
    assert demos.obs.shape == (12, 3, 8) and demos.actions.shape == (12, 3, 1)
    assert demos.rewards.shape == demos.dones.shape == demos.holding.shape == (12, 3)
    assert np.all(np.abs(demos.actions) <= 1.0)
    # the raw (unnormalized) observations, as the env gives them: unit cos/sin pairs
    np.testing.assert_allclose(demos.obs[..., 0] ** 2 + demos.obs[..., 1] ** 2, 1.0, atol=1e-6)
    # the teacher's actions are its own on those states
    from lorentz_gym.task import decode_observation

    theta, theta_dot, target = decode_observation(demos.obs[0], teacher.config.omega0)
    first = teacher.step(theta, theta_dot, target, np.zeros(3), np.zeros(3))[0] / teacher.config.alpha_max
    np.testing.assert_allclose(demos.actions[0, :, 0], first, atol=1e-6)


def test_discrete_demonstrations_are_the_teachers_level_indices():
    from stable_baselines3.common.vec_env import VecNormalize

    import lorentz_gym
    from lorentz_gym.task import decode_observation

    discrete = BankOptimalPolicy(EnvConfig.from_kwargs(action_type="discrete"), N_TARGETS)
    venv = VecNormalize(lorentz_gym.make_sb3_vec_env(3, seed=1, action_type="discrete"), gamma=0.99)
    demos = collect_demonstrations(venv, discrete, 12)
    assert demos.actions.shape == (12, 3, 1)
    levels = demos.actions.astype(np.int64)
    assert np.array_equal(levels, demos.actions) and levels.min() >= 0 and levels.max() < len(discrete.levels)
    theta, theta_dot, target = decode_observation(demos.obs[0], discrete.config.omega0)
    alpha = discrete.step(theta, theta_dot, target, np.zeros(3), np.zeros(3))[0]
    np.testing.assert_array_equal(levels[0, :, 0], np.abs(alpha[:, None] - discrete.levels).argmin(axis=1))


def test_the_discrete_cloning_loss_is_the_cross_entropy_of_the_teachers_level():
    import torch
    from stable_baselines3 import PPO

    import lorentz_gym

    venv = lorentz_gym.make_sb3_vec_env(2, action_type="discrete")
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=16, seed=0, device="cpu")
    obs = torch.zeros((5, 8))
    levels = torch.tensor([[0.0], [6.0], [3.0], [3.0], [1.0]])
    with torch.no_grad():
        loss, _ = cloning_loss(model.policy, obs, levels, margin=0.3)
        logits = model.policy.action_net(model.policy.mlp_extractor(model.policy.extract_features(obs))[0])
    expected = torch.nn.functional.cross_entropy(logits, levels.reshape(-1).long())
    assert float(loss) == pytest.approx(float(expected)) and float(loss) > 0.0


def test_a_cli_run_with_demonstrations_records_them(tmp_path):
    import gymnasium as gym

    import lorentz_gym  # noqa: F401
    from agents import make_policy
    from agents.cli import main

    out = tmp_path / "out"
    argv = tiny_train_argv(out, "continuous", "[agents.features.PolePhaseFeatures]", (f"imitation={TINY}",))
    assert main(argv) == 0
    manifest = json.loads((out / "ppo-continuous.manifest.json").read_text())
    record = manifest["imitation"]
    assert record["env_steps"] == 8 * 4 and record["warm_start_samples"] == 4 * 4  # the first half of 8 steps
    assert record["settings"]["n_targets"] == N_TARGETS and len(record["warm_start_cloning_loss"]) == 1
    assert record["cloning_steps"] > 0 and record["teacher"].startswith("agents.policies.optimal.BankOptimalPolicy")
    policy = make_policy("ppo", gym.make("LorentzPendulum-v0"), directory=out)
    obs, _ = gym.make("LorentzPendulum-v0").reset(seed=0)
    assert policy(obs).shape == (1,)
    # null switches them off; discrete actions are refused with one line and exit 2
    off = tmp_path / "off"
    assert main(tiny_train_argv(off, "continuous", "[agents.features.PolePhaseFeatures]", ("imitation=null",))) == 0
    assert json.loads((off / "ppo-continuous.manifest.json").read_text())["imitation"] is None


def test_discrete_demonstrations_train_through_the_cli(tmp_path):
    import gymnasium as gym

    import lorentz_gym  # noqa: F401
    from agents import make_policy
    from agents.cli import main

    out = tmp_path / "d"
    argv = tiny_train_argv(out, "discrete", "[agents.features.PolePhaseFeatures]", (f"imitation={TINY}",))
    assert main(argv) == 0
    record = json.loads((out / "ppo-discrete.manifest.json").read_text())["imitation"]
    assert record["env_steps"] == 8 * 4 and record["cloning_steps"] > 0
    assert 0.0 <= record["full_charge_share"] <= 1.0
    env = gym.make("LorentzPendulum-v0", action_type="discrete")
    action = make_policy("ppo", env, directory=out)(env.reset(seed=0)[0])
    assert env.action_space.contains(int(np.asarray(action)))


def test_imitation_is_refused_for_off_policy_algorithms_on_the_cli(tmp_path, capsys):
    from agents.cli import main

    argv = ["train", "--algo", "dqn", "--action-type", "discrete", "--out", str(tmp_path / "q"), "--timesteps", "64"]
    assert main([*argv, "--hp", f"imitation={TINY}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "imitation trains ppo/a2c only" in err[0]


@pytest.mark.parametrize("clone_hold", [True, False])
def test_the_warm_start_fits_the_policy_toward_the_teacher(teacher, clone_hold):
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    import lorentz_gym
    from agents.imitation import warm_start

    venv = VecNormalize(lorentz_gym.make_sb3_vec_env(8, seed=2), gamma=0.99)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=64, seed=0, device="cpu")
    settings = ImitationSettings(
        steps=24, epochs=30, batch_size=64, aux_steps=2, n_targets=N_TARGETS, clone_hold=clone_hold
    )
    record, callback = warm_start(model, venv, settings, seed=0)
    assert record["env_steps"] == 24 * 8 and record["warm_start_samples"] == 12 * 8
    assert record["settings"]["clone_hold"] is clone_hold and callback is not None
    losses = record["warm_start_cloning_loss"]
    assert len(losses) == 30 and losses[-1] < losses[0]  # the clone gets closer to the teacher
    assert float(model.policy.log_std.detach()[0]) == -1.0
    with torch.no_grad():
        assert torch.isfinite(model.policy.action_net.weight).all()
