"""Loading learned agents safely: checked files, no unpickling, and every shipped agent works."""

from __future__ import annotations

import base64
import io
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("torch")

from agents.learned import (  # noqa: E402
    ALGOS,
    LearnedPolicy,
    check_algo_action_type,
    load_learned_policy,
    read_obs_stats,
    sha256_of,
    trained_paths,
    write_obs_stats,
)
from agents.learned_eval import evaluate_policy_success  # noqa: E402

PAIRS = [(algo, t) for algo, types in ALGOS.items() for t in types]


def _copy_agent(tmp_path: Path, algo: str = "ppo", action_type: str = "continuous") -> dict[str, Path]:
    src = trained_paths(algo, action_type)
    dst = trained_paths(algo, action_type, tmp_path)
    for key, p in src.items():
        if p.is_file():
            shutil.copyfile(p, dst[key])
    return dst


def _rewrite_sha(paths: dict[str, Path]) -> None:
    """Make the manifest agree with the files on disk (what a careless or hostile copier would do)."""
    manifest = json.loads(paths["manifest"].read_text())
    for entry in manifest["files"].values():
        p = paths["manifest"].parent / entry["path"]
        entry["sha256"] = sha256_of(p)
        entry["bytes"] = p.stat().st_size
    paths["manifest"].write_text(json.dumps(manifest))


class _Marker:
    """Unpickling this object creates a file: proof that a pickle was loaded."""

    def __init__(self, path: str) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.touch, (Path(self.path),))


def test_unsupported_pairs_raise_naming_the_supported_ones():
    for algo, action_type in (("sac", "discrete"), ("td3", "discrete"), ("dqn", "continuous")):
        with pytest.raises(ValueError, match="supported pairs: ppo: continuous/discrete"):
            check_algo_action_type(algo, action_type)
    with pytest.raises(ValueError, match="algo must be one of"):
        check_algo_action_type("ddpg", "continuous")
    from agents.policies import make_policy

    with pytest.raises(ValueError, match="does not support action_type 'discrete'"):
        make_policy("sac", gym.make("LorentzPendulum-v0", action_type="discrete"))
    with pytest.raises(ValueError, match="does not support action_type 'continuous'"):
        make_policy("dqn", gym.make("LorentzPendulum-v0"))


@pytest.mark.parametrize(("algo", "action_type"), PAIRS)
def test_every_shipped_agent_loads_small_and_beats_random(algo, action_type):
    from agents.policies import make_policy

    paths = trained_paths(algo, action_type)
    assert paths["model"].stat().st_size < 5 * 1024 * 1024
    manifest = json.loads(paths["manifest"].read_text())
    assert manifest["algo"] == algo and manifest["action_type"] == action_type
    for key in ("command", "seed", "versions", "steps_per_second", "train_wall_time_s", "periodic_eval", "final_eval"):
        assert key in manifest, key
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    policy = make_policy(algo, env)
    assert isinstance(policy, LearnedPolicy) and policy.algo == algo and policy.action_type == action_type
    seed = 424_242  # not a training, model-selection, final or learning-curve seed
    kw = {"action_type": action_type}
    ours = evaluate_policy_success(lambda o: policy.predict(o)[0], kw, 20, seed)
    space = env.action_space
    space.seed(0)
    rnd = evaluate_policy_success(lambda o: np.stack([space.sample() for _ in range(len(o))]), kw, 20, seed)
    assert ours["success_rate"] > rnd["success_rate"] or ours["mean_return"] > rnd["mean_return"] + 50
    # one observation and a batch give the same actions (numpy actor, row by row)
    batch = np.stack([env.reset(seed=s)[0] for s in range(4)])
    actions, state = policy.predict(batch)
    assert state is None and len(actions) == 4
    for i in range(4):
        np.testing.assert_array_equal(np.asarray(policy.predict(batch[i])[0]), np.asarray(actions[i]))


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_make_policy_directory_and_env_kinds(tmp_path, action_type):
    from agents.policies import make_policy
    from lorentz_gym import make_sb3_vec_env

    _copy_agent(tmp_path, "ppo", action_type)
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    policy = make_policy("ppo", env, directory=tmp_path)
    assert policy.manifest["action_type"] == action_type
    assert make_policy("ppo", env.unwrapped.config, directory=tmp_path).action_type == action_type
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=3, vectorization_mode="vector_entry_point", backend="reference")
    if action_type == "continuous":
        actions, _ = make_policy("ppo", venv).predict(venv.reset(seed=0)[0])
        assert actions.shape == (3, 1)
    sb3_env = make_sb3_vec_env(2, seed=0, action_type=action_type, backend="reference")
    assert make_policy("ppo", sb3_env).action_type == action_type
    with pytest.raises(FileNotFoundError, match="lorentz-gym train --algo a2c"):
        make_policy("a2c", env, directory=tmp_path)


def test_removed_stats_file_is_an_error(tmp_path):
    paths = _copy_agent(tmp_path)
    paths["vecnormalize"].unlink()
    with pytest.raises(ValueError, match=r"vecnormalize\.npz"):
        load_learned_policy("ppo", gym.make("LorentzPendulum-v0"), tmp_path)


def test_swapped_zip_is_rejected(tmp_path):
    paths = _copy_agent(tmp_path, "ppo", "continuous")
    discrete = trained_paths("ppo", "discrete")
    shutil.copyfile(discrete["model"], paths["model"])
    env = gym.make("LorentzPendulum-v0")
    with pytest.raises(ValueError, match=r"ppo-continuous\.zip does not match its manifest"):
        load_learned_policy("ppo", env, tmp_path)
    # even with the manifest's hashes rewritten to match, the network does not fit the env (the discrete
    # network takes the 8 raw entries, the continuous agent's manifest names 3 input features, and it has 7 outputs)
    _rewrite_sha(paths)
    with pytest.raises(ValueError, match="network (takes 8 inputs|has 7 outputs)"):
        load_learned_policy("ppo", env, tmp_path)


def test_tampered_file_sha_mismatch_names_the_file(tmp_path):
    paths = _copy_agent(tmp_path)
    mean, var, clip, eps = read_obs_stats(paths["vecnormalize"])
    write_obs_stats(paths["vecnormalize"], mean + 1.0, var, clip, eps)
    with pytest.raises(ValueError, match=r"ppo-continuous\.vecnormalize\.npz does not match its manifest"):
        load_learned_policy("ppo", gym.make("LorentzPendulum-v0"), tmp_path)


def test_manifest_action_type_and_observation_shape_checked(tmp_path):
    paths = _copy_agent(tmp_path)
    manifest = json.loads(paths["manifest"].read_text())
    env = gym.make("LorentzPendulum-v0")
    paths["manifest"].write_text(json.dumps({**manifest, "action_type": "discrete"}))
    with pytest.raises(ValueError, match="action_type 'discrete', env has 'continuous'"):
        load_learned_policy("ppo", env, tmp_path)
    paths["manifest"].write_text(json.dumps({**manifest, "observation_shape": [9]}))
    with pytest.raises(ValueError, match=r"observation_shape \[9\]"):
        load_learned_policy("ppo", env, tmp_path)
    paths["manifest"].unlink()
    with pytest.raises(ValueError, match="manifest.json is missing"):
        load_learned_policy("ppo", env, tmp_path)


def test_crafted_pickles_are_never_unpickled(tmp_path):
    marker = tmp_path / "pwned"
    env = gym.make("LorentzPendulum-v0")
    payload = pickle.dumps(_Marker(str(marker)))
    # 1. a pickle in place of the statistics (manifest hashes made to agree): refused, not loaded
    paths = _copy_agent(tmp_path)
    paths["vecnormalize"].write_bytes(payload)
    _rewrite_sha(paths)
    with pytest.raises(ValueError, match="unreadable as a plain .npz"):
        load_learned_policy("ppo", env, tmp_path)
    assert not marker.exists()
    with pytest.raises(ValueError):
        read_obs_stats(paths["vecnormalize"])
    # an old-style .vecnormalize.pkl beside the agent is never even opened
    paths = _copy_agent(tmp_path)
    (tmp_path / "ppo-continuous.vecnormalize.pkl").write_bytes(payload)
    load_learned_policy("ppo", env, tmp_path)
    assert not marker.exists()
    # 2. an SB3 zip whose pickled "data" member would run code: only policy.pth is read
    crafted = tmp_path / "crafted.zip"
    with zipfile.ZipFile(paths["model"]) as src, zipfile.ZipFile(crafted, "w") as dst:
        for item in src.namelist():
            if item == "data":
                data = json.loads(src.read(item))
                data["observation_space"][":serialized:"] = base64.b64encode(payload).decode()
                dst.writestr(item, json.dumps(data))
            else:
                dst.writestr(item, src.read(item))
    shutil.copyfile(crafted, paths["model"])
    _rewrite_sha(paths)
    policy = load_learned_policy("ppo", env, tmp_path)
    policy.predict(env.reset(seed=0)[0])
    assert not marker.exists()
    # 3. a policy.pth holding a pickled object: torch.load(weights_only=True) refuses it
    with zipfile.ZipFile(crafted) as src, zipfile.ZipFile(paths["model"], "w") as dst:
        for item in src.namelist():
            if item == "policy.pth":
                buf = io.BytesIO()
                pickle.dump({"mlp_extractor.policy_net.0.weight": _Marker(str(marker))}, buf)
                dst.writestr(item, buf.getvalue())
            else:
                dst.writestr(item, src.read(item))
    _rewrite_sha(paths)
    with pytest.raises(ValueError, match="cannot read its weights"):
        load_learned_policy("ppo", env, tmp_path)
    assert not marker.exists()


def test_stats_file_round_trip_and_validation(tmp_path):
    p = tmp_path / "s.npz"
    write_obs_stats(p, np.arange(8.0), np.ones(8), 10.0, 1e-8)
    mean, var, clip, eps = read_obs_stats(p, (8,))
    np.testing.assert_array_equal(mean, np.arange(8.0))
    assert clip == 10.0 and eps == 1e-8
    with pytest.raises(ValueError, match="does not match the observation"):
        read_obs_stats(p, (9,))
    write_obs_stats(p, np.full(8, np.nan), np.ones(8), 10.0, 1e-8)
    with pytest.raises(ValueError, match="finite"):
        read_obs_stats(p)
    p.write_bytes(b"")
    with pytest.raises(ValueError, match=r"s\.npz"):
        read_obs_stats(p)


def test_aggregation_known_iqm_and_interval():
    pytest.importorskip("rliable")
    from agents.learned_stats import aggregate_over_seeds

    # 8 runs: the IQM is the mean of the middle 50% (4 values: 0.3, 0.4, 0.5, 0.6) = 0.45
    scores = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1.0]
    out = aggregate_over_seeds({"x": scores, "flat": [0.9] * 5}, reps=2000)
    x = out["x"]
    assert x["n_runs"] == 8
    assert x["iqm"] == pytest.approx(0.45)
    assert x["mean"] == pytest.approx(np.mean(scores))
    assert x["iqm_ci"][0] <= 0.45 <= x["iqm_ci"][1] and x["iqm_ci"][0] < x["iqm_ci"][1]
    assert x["mean_ci"][0] <= x["mean"] <= x["mean_ci"][1]
    # identical runs: a degenerate interval at the value
    assert out["flat"]["iqm"] == pytest.approx(0.9)
    assert out["flat"]["iqm_ci"] == pytest.approx([0.9, 0.9])
    with pytest.raises(ValueError, match="finite"):
        aggregate_over_seeds({"bad": [0.1, float("nan")]})


def test_aggregation_interval_depends_only_on_scores_and_seed():
    """rliable resamples from the global NumPy RNG; the interval must not depend on its state."""
    pytest.importorskip("rliable")
    from agents.learned_stats import aggregate_over_seeds

    scores = {"x": [0.99, 0.79, 0.85, 0.5, 0.38]}
    np.random.seed(123)
    first = aggregate_over_seeds(scores, reps=2000)["x"]
    np.random.seed(456)
    np.random.random(17)
    after = np.random.get_state()
    second = aggregate_over_seeds(scores, reps=2000)["x"]
    assert first["mean_ci"] == second["mean_ci"] and first["iqm_ci"] == second["iqm_ci"]
    # the caller's global state is left as it was
    restored = np.random.get_state()
    assert after[0] == restored[0] and np.array_equal(after[1], restored[1]) and after[2:] == restored[2:]
    # another seed draws other resamples
    other = aggregate_over_seeds(scores, reps=2000, seed=1)["x"]
    assert other["mean_ci"] != first["mean_ci"] or other["iqm_ci"] != first["iqm_ci"]


def test_training_evaluation_and_lorentz_gym_evaluate_agree_on_every_episode():
    """The trainer's evaluation and the evaluator score the same episodes with the one rule (issue 10)."""
    from agents.policies import make_policy
    from agents.rollouts import run_episodes
    from agents.scenarios import Scenario

    env = gym.make("LorentzPendulum-v0")
    policy = make_policy("ppo", env)  # stateless, so both callers give it the same inputs
    train_eval = evaluate_policy_success(lambda obs: policy.predict(obs)[0], {}, n_episodes=12, seed=321)
    scenarios = [
        Scenario(name=f"e{i}", theta=float(th), theta_dot=float(w), target=float(tg))
        for i, (th, w, tg) in enumerate(train_eval["start"])
    ]
    episodes = run_episodes(policy, scenarios, {}, seed=321)
    assert [e.success for e in episodes] == [bool(s) for s in train_eval["success"]]
    assert 0 < sum(e.success for e in episodes)
    for e, t in zip(episodes, train_eval["capture_time_s"], strict=True):
        assert (e.capture_time_s is None and np.isnan(t)) or e.capture_time_s == pytest.approx(t)
