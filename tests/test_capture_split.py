"""benchmarks/capture_split.py: the split of a capture time into approach and settling, and its CLI."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from _benchmark_scripts import load_benchmark


def _script():
    return load_benchmark("capture_split")


def test_split_episode_first_entry_capture_and_re_entries():
    split = _script().split_episode
    t = 30.0 * np.arange(7)
    assert split(t, np.array([1.0, 0.04, 0.2, 0.03, 0.1, 0.01, 0.02]), 0.05) == {
        "first_entry_s": 30.0,
        "capture_s": 150.0,
        "re_entries": 2,
    }
    assert split(t[:3], np.array([0.01, 0.02, 0.0]), 0.05) == {"first_entry_s": 0.0, "capture_s": 0.0, "re_entries": 0}
    assert split(t[:3], np.array([1.0, 0.01, 0.2]), 0.05) is None  # entered, not held: no capture


def test_approach_charge_counts_the_commands_before_the_first_entry():
    charge = _script().approach_charge
    alphas = np.array([0.0, 3.0, -3.0, 1.5, 0.3, -2.9])  # [0] is the reset, not a command
    assert charge(alphas, 3, 3.0) == pytest.approx({"mean_abs_alpha_fraction": 5 / 6, "full_charge_share": 2 / 3})
    assert charge(alphas, 5, 3.0)["full_charge_share"] == pytest.approx(3 / 5)  # 2.9 >= 0.95 * 3
    assert charge(alphas, 0, 3.0) is None  # started inside the tolerance: no approach


def test_discounted_return():
    ret = _script().discounted_return
    assert ret(np.array([1.0, 2.0, 3.0]), 0.5) == pytest.approx(1.0 + 1.0 + 0.75)
    assert ret(np.array([1.0, 2.0, 3.0]), 1.0) == pytest.approx(6.0)
    assert ret(np.array([]), 0.9) == 0.0


def test_quick_suite_writes_the_table(tmp_path, monkeypatch):
    script = _script()
    monkeypatch.setattr(script, "compute_optimal_times", lambda scenarios, *a, **k: [600.0] * len(scenarios))
    # a DP stand-in whose time to go is 0 everywhere: every approach command then loses one period
    real = script.make_policy
    zero = SimpleNamespace(interpolate=lambda theta, v: np.zeros(np.shape(theta)))
    fake_dp = SimpleNamespace(solution=lambda target: zero)
    monkeypatch.setattr(script, "make_policy", lambda name, env, **k: fake_dp if name == "optimal" else real(name, env))
    assert script.main(["--policies", "energy-switching", "--action-types", "continuous", "--scenarios", "quick",
                        "--out-dir", str(tmp_path), "--no-progress"]) == 0  # fmt: skip
    doc = json.loads((tmp_path / "capture-split.json").read_text())
    (group,) = doc["groups"]
    assert group["policy"] == "energy-switching" and group["episodes"] == 16
    assert group["scored"] == group["successes"] == len(group["rows"]) > 0
    for row in group["rows"]:
        assert 0.0 <= row["first_entry_s"] <= row["capture_s"] and row["re_entries"] >= 0
        if row["approach_charge"] is not None:
            assert 0.0 <= row["approach_charge"]["full_charge_share"] <= 1.0
            assert 0.0 <= row["approach_charge"]["mean_abs_alpha_fraction"] <= 1.0
    assert 0.0 < group["median_approach_abs_alpha_fraction"] <= 1.0
    for row in group["rows"]:
        if row["dp_periods_lost"] is not None:
            assert sum(row["dp_periods_lost"].values()) == pytest.approx(row["first_entry_s"] / 30.0)
    assert set(group["mean_dp_periods_lost"]) == {"full", "partial", "low"}
    capture = np.median([r["capture_s"] / 600.0 for r in group["rows"]])
    assert group["median_capture_over_optimal"] == pytest.approx(capture)
    assert "| energy-switching | continuous |" in (tmp_path / "capture-split.md").read_text()
    # the return columns: the env's reward over every episode, discounted at the default 0.995 and not
    assert group["gamma"] == 0.995
    assert group["mean_discounted_return"] < group["mean_return"]  # the reward is positive on a held target
    assert "mean return (γ = 0.995)" in (tmp_path / "capture-split.md").read_text()


def test_trajectory_rewards_sum_to_the_episode_return():
    """The rollouts' per-step ``reward`` trajectory (0 at the reset) is what ``return_`` sums."""
    import gymnasium as gym

    import lorentz_gym
    from agents.evaluate import run_episodes
    from agents.policies import make_policy
    from agents.scenarios import load_scenarios

    scenarios = load_scenarios("quick")[:3]
    policy = make_policy("energy-switching", gym.make(lorentz_gym.ENV_ID))
    for res in run_episodes(policy, scenarios, keep_trajectories=True):
        reward = res.trajectory["reward"]
        assert reward.shape == res.trajectory["time"].shape and reward[0] == 0.0
        assert float(np.sum(reward)) == pytest.approx(res.return_, rel=1e-12)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--policies", "nope"], "--policies: 'nope' is not one of"),
        (["--action-types", "both"], "--action-types: 'both' is not one of"),
        (["--policies", "sac", "--action-types", "discrete"], "leave no supported pair"),
        (["--scenarios", "no-such-suite.json"], "no-such-suite.json"),
        (["--gamma", "0"], "--gamma must be in (0, 1]"),
        (["--gamma", "1.5"], "--gamma must be in (0, 1]"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, capsys, argv, message):
    assert _script().main([*argv, "--out-dir", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("capture_split.py: error:") and message in err[0]
    assert not (tmp_path / "out" / "capture-split.md").exists()


def test_time_lost_is_zero_on_the_dp_path_and_split_by_charge():
    lost = _script().time_lost
    # the DP's own path: one period less to go per command
    assert lost(np.array([4.0, 3.0, 2.0, 1.0, 0.0]), np.array([0.0, 3.0, 3.0, -3.0, 3.0]), 4, 3.0) == {
        "full": 0.0,
        "partial": 0.0,
        "low": 0.0,
    }
    # a partial command that keeps T (loses 1), a low one that raises it by 2 (loses 3), then the DP's path
    to_go = np.array([5.0, 5.0, 7.0, 6.0, 5.0, 4.0])
    alphas = np.array([0.0, 1.5, 0.2, -3.0, 3.0, 2.9])
    assert lost(to_go, alphas, 5, 3.0) == pytest.approx({"full": 0.0, "partial": 1.0, "low": 3.0})
    # the sum is the lateness of the first entry plus the DP time left there
    assert sum(lost(to_go, alphas, 5, 3.0).values()) == pytest.approx(5 + to_go[5] - to_go[0])
    assert lost(to_go, alphas, 0, 3.0) is None
