"""benchmarks/probe_curve_score.py: a train --out folder scored on the learning-curve draw."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from _benchmark_scripts import load_benchmark

pytest.importorskip("torch")

ROOT = Path(__file__).resolve().parent.parent
TRAINED = ROOT / "agents" / "trained"


def _script():
    return load_benchmark("probe_curve_score")


def _copy(dst: Path, stem: str) -> None:
    for suffix in (".zip", ".vecnormalize.npz", ".manifest.json"):
        shutil.copy(TRAINED / f"{stem}{suffix}", dst / f"{stem}{suffix}")


def test_score_matches_the_curve_draw_of_the_shipped_agent(tmp_path, capsys):
    from agents.learned_eval import CURVE_EVAL_SEED, evaluate_policy_success
    from agents.policies import make_policy

    script = _script()
    _copy(tmp_path, "ppo-continuous")
    assert script.main([str(tmp_path), "--curve-episodes", "6"]) == 0
    row = json.loads(capsys.readouterr().out.strip())
    policy = make_policy("ppo", gym.make("LorentzPendulum-v0", action_type="continuous"), directory=tmp_path)
    ev = evaluate_policy_success(policy, {"action_type": "continuous"}, 6, CURVE_EVAL_SEED)
    assert row["curve_success"] == ev["success_rate"]
    assert [f["episode"] for f in row["curve_failed"]] == [i for i, ok in enumerate(ev["success"]) if not ok]
    manifest = json.loads((tmp_path / "ppo-continuous.manifest.json").read_text())
    assert row["held_out_success"] == manifest["final_eval"]["success_rate"]
    assert row["seed"] == manifest["seed"]


def test_seed_scores_another_draw(tmp_path, capsys):
    from agents.learned_eval import evaluate_policy_success
    from agents.policies import make_policy

    script = _script()
    _copy(tmp_path, "ppo-continuous")
    assert script.main([str(tmp_path), "--curve-episodes", "4", "--seed", "40000000"]) == 0
    row = json.loads(capsys.readouterr().out.strip())
    policy = make_policy("ppo", gym.make("LorentzPendulum-v0", action_type="continuous"), directory=tmp_path)
    ev = evaluate_policy_success(policy, {"action_type": "continuous"}, 4, 40_000_000)
    assert row["curve_seed"] == 40_000_000 and row["curve_n_episodes"] == 4
    assert row["curve_success"] == ev["success_rate"]
    assert "curve_capture_s" not in row
    assert script.main([str(tmp_path), "--curve-episodes", "4", "--seed", "40000000", "--per-episode"]) == 0
    times = json.loads(capsys.readouterr().out.strip())["curve_capture_s"]
    assert len(times) == 4
    for ok, t, t_ev in zip(ev["success"], times, ev["capture_time_s"], strict=True):
        assert (t is None) if not ok else t == t_ev
    with pytest.raises(SystemExit) as exc:
        script.main([str(tmp_path), "--seed", "-1"])
    assert exc.value.code == 2


def test_bad_folders_and_counts_exit_2(tmp_path, capsys):
    script = _script()
    assert script.main([str(tmp_path / "missing")]) == 2
    assert "exactly one" in capsys.readouterr().err
    _copy(tmp_path, "ppo-continuous")
    _copy(tmp_path, "ppo-discrete")
    assert script.main([str(tmp_path)]) == 2
    with pytest.raises(SystemExit) as exc:
        script.main([str(tmp_path), "--curve-episodes", "0"])
    assert exc.value.code == 2


def test_reference_adds_paired_capture_statistics(tmp_path, capsys):
    script = _script()
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    _copy(a, "ppo-continuous")
    _copy(b, "ppo-continuous")
    assert script.main([str(a), "--curve-episodes", "4", "--reference", str(b)]) == 0
    row = json.loads(capsys.readouterr().out.strip())
    paired = row["paired"]
    assert "curve_capture_s" not in row and paired["reference"] == str(b)
    # the same agent against itself: identical captures
    assert paired["n_both"] == round(4 * row["curve_success"]) and paired["share_later"] == 0.0
    if paired["n_both"]:
        assert paired["median_ratio"] == 1.0 and paired["median_capture_s"] == paired["reference_median_capture_s"]
    assert script.main([str(a), "--reference", str(tmp_path / "missing")]) == 2


def test_paired_capture_counts_only_episodes_both_capture():
    script = _script()
    out = script.paired_capture([100.0, None, 300.0, 400.0], [200.0, 50.0, None, 400.0])
    assert out == {
        "n_both": 2,
        "median_capture_s": 250.0,
        "reference_median_capture_s": 300.0,
        "median_ratio": 0.75,
        "share_later": 0.0,
    }
    assert script.paired_capture([None], [1.0]) == {"n_both": 0}
    with pytest.raises(ValueError, match="same episodes"):
        script.paired_capture([1.0], [1.0, 2.0])


def test_scenarios_scores_a_suite_as_the_control_benchmark(tmp_path, capsys):
    from agents.evaluate import evaluate
    from agents.policies import make_policy
    from agents.scenarios import load_scenarios

    script = _script()
    _copy(tmp_path, "ppo-discrete")
    assert script.main([str(tmp_path), "--curve-episodes", "2", "--scenarios", "quick"]) == 0
    suite = json.loads(capsys.readouterr().out.strip())["suite"]
    env = gym.make("LorentzPendulum-v0", action_type="discrete")
    policy = make_policy("ppo", env, directory=tmp_path)
    _, episodes = evaluate(policy, load_scenarios("quick"), {"action_type": "discrete"}, optimal=False)
    assert suite["scenarios"] == "quick" and suite["n"] == len(episodes)
    assert suite["n_success"] == sum(e.success for e in episodes)
    assert suite["failed"] == [e.name for e in episodes if not e.success]
    assert script.main([str(tmp_path), "--curve-episodes", "2", "--scenarios", str(tmp_path / "missing.json")]) == 2
    assert "error" in capsys.readouterr().err


def test_suite_env_kwargs_score_the_suite_on_a_changed_env(tmp_path, capsys):
    from agents.evaluate import evaluate
    from agents.policies import make_policy
    from agents.scenarios import load_scenarios

    script = _script()
    _copy(tmp_path, "ppo-discrete")
    argv = [str(tmp_path), "--curve-episodes", "2", "--scenarios", "quick", "--suite-env-kwargs", '{"alpha_gain": 0.5}']
    assert script.main(argv) == 0
    suite = json.loads(capsys.readouterr().out.strip())["suite"]
    kwargs = {"action_type": "discrete", "alpha_gain": 0.5}
    assert suite["env_kwargs"] == kwargs
    policy = make_policy("ppo", gym.make("LorentzPendulum-v0", action_type="discrete"), directory=tmp_path)
    _, episodes = evaluate(policy, load_scenarios("quick"), kwargs, optimal=False)
    assert suite["n_success"] == sum(e.success for e in episodes)
    _, nominal = evaluate(policy, load_scenarios("quick"), {"action_type": "discrete"}, optimal=False)
    assert [e.capture_time_s for e in episodes] != [e.capture_time_s for e in nominal]  # the gain did act


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--suite-env-kwargs", '{"alpha_gain": 0.5}'], "--suite-env-kwargs needs --scenarios"),
        (["--scenarios", "quick", "--suite-env-kwargs", '{"no_such_key": 1}'], "no_such_key"),
        (["--scenarios", "quick", "--suite-env-kwargs", "[1]"], "--suite-env-kwargs"),
    ],
)
def test_bad_suite_env_kwargs_exit_2(tmp_path, capsys, extra, message):
    with pytest.raises(SystemExit) as exc:
        _script().main([str(tmp_path), *extra])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_dp_times_add_the_reports_capture_over_optimal(tmp_path, capsys):
    from agents.learned_eval import CURVE_EVAL_SEED

    script = _script()
    run, dp = tmp_path, tmp_path / "dp"  # the run folder's one manifest is at its top; the DP times in a subfolder
    dp.mkdir()
    _copy(run, "ppo-continuous")
    cache = dp / f"optimal-times-{CURVE_EVAL_SEED}-4.json"
    optimal = [1000.0, None, 2000.0, 500.0]
    cache.write_text(json.dumps({"seed": CURVE_EVAL_SEED, "n": 4, "start": [], "optimal_time_s": optimal}))
    assert script.main([str(run), "--curve-episodes", "4", "--per-episode"]) == 0
    times = json.loads(capsys.readouterr().out.strip())["curve_capture_s"]
    assert script.main([str(run), "--curve-episodes", "4", "--dp-times", str(dp)]) == 0
    row = json.loads(capsys.readouterr().out.strip())
    assert "curve_capture_s" not in row
    ratios = sorted(t / o for t, o in zip(times, optimal, strict=True) if t is not None and o)
    expected = None if not ratios else float(np.median(ratios))
    assert row["curve_median_capture_over_optimal"] == expected
    # a cache of another draw is refused, not read
    cache.write_text(json.dumps({"seed": CURVE_EVAL_SEED, "n": 4, "start": [], "optimal_time_s": optimal[:3]}))
    assert script.main([str(run), "--curve-episodes", "4", "--dp-times", str(dp)]) == 2
    assert "DP times of the curve draw" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        script.main([str(run), "--dp-times", str(dp), "--seed", "40000000"])
    assert exc.value.code == 2
