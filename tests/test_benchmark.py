"""The control benchmark's plumbing: runs, tables, output files, the CLI wrapper."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from agents.policies.base import config_of
from agents.scenarios import PAPER_SCENARIO, Scenario, save_scenarios

ROOT = Path(__file__).resolve().parents[1]


def _load_control():
    import agents.benchmark

    return agents.benchmark


class Feedback:
    """A simple closed-loop law (test double for a policy): alpha = alpha_max * sign(rate * sin_error)."""

    def __init__(self, env) -> None:
        self.discrete = config_of(env).action_type == "discrete"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        o = np.asarray(observation, dtype=np.float64).reshape(-1, 8)
        u = np.where(o[:, 2] * o[:, 5] > 0, 1.0, -1.0 / 3.0)
        a = np.where(u > 0, 6, 2).astype(np.int64) if self.discrete else u.astype(np.float32)[:, None]
        return (a[0] if np.ndim(observation) == 1 else a), state


class FakeOptimal(Feedback):
    """Feedback plus a min_time value function (100 s per rad of angle error; None at the equilibria)."""

    def solution(self, target):
        return SimpleNamespace(solve_seconds=1.5, iterations=3)

    def min_time(self, theta, theta_dot, target):
        if theta_dot == 0.0 and math.sin(theta) == 0.0:
            return None
        return 100.0 * abs(math.remainder(theta - target, 2 * math.pi)) + 30.0


def _factory(name, env):
    if name == "ppo":
        raise FileNotFoundError("agents/trained/ppo-continuous.zip not found")
    return FakeOptimal(env) if name == "optimal" else Feedback(env)


SCEN = [
    PAPER_SCENARIO,
    Scenario("start-at-0", 0.0, 0.0, 1.0, "hard"),
    Scenario("d1", 1.0, 0.001, 2.0, "draw"),
    Scenario("d2", 4.0, -0.001, 5.0, "draw"),
]


def test_benchmark_outputs(tmp_path, monkeypatch):
    ctl = _load_control()
    monkeypatch.setattr(ctl, "make_policy", _factory)
    f = save_scenarios(tmp_path / "s.json", SCEN)
    out = tmp_path / "res"
    argv = ["--scenarios", str(f), "--out-dir", str(out), "--variants", "R_1.1", "dt_60", "--no-progress"]
    argv += ["--policies", "energy-switching", "optimal", "ppo", "--jobs", "2"]
    assert ctl.main(argv) == 0
    names = {p.name for p in out.iterdir()}
    assert {"control.md", "control.json", "control-robustness.json"} <= names
    assert {"control-paths.png", "control-alpha.png", "control-ratios.png", "control-policy-maps.png"} <= names
    assert {
        f"control-{p}-{a}.json" for p in ("energy-switching", "optimal") for a in ("continuous", "discrete")
    } <= names
    summary = json.loads((out / "control.json").read_text())
    assert set(summary["runs"]) == {
        f"{p}/{a}" for p in ("energy-switching", "optimal") for a in ("continuous", "discrete")
    }
    assert set(summary["runs"]["optimal/discrete"]) == {"nominal", "R_1.1", "dt_60"}
    assert "ppo/continuous" in summary["unavailable"]
    doc = json.loads((out / "control-optimal-continuous.json").read_text())
    assert [e["name"] for e in doc["episodes"]] == [s.name for s in SCEN]
    assert doc["episodes"][1]["optimal_time_s"] is None and doc["episodes"][0]["optimal_time_s"] > 0
    # the dt=60 runs have 200 steps of 60 s (the same 12 000 s)
    rob = json.loads((out / "control-robustness.json").read_text())["runs"]
    assert len(rob["optimal/continuous/dt_60"]) == len(SCEN)
    # DP precompute: 4 distinct targets x 2 action types x 2 control periods
    assert summary["dp"]["solves"] == 16 and summary["dp"]["solve_seconds_sum"] == 16 * 1.5
    md = (out / "control.md").read_text()
    assert "| policy | action | nominal | R x1.1 | dt 60 s |" in md
    assert "not available" in md and "## Versions" in md and str(f.name) in md
    for key, s in summary["runs"].items():
        assert f"| {key.split('/')[0]} | {key.split('/')[1]} | {s['nominal']['successes']}/4" in md


def test_nominal_and_variant_results_differ_and_match_evaluate(tmp_path, monkeypatch):
    from agents.evaluate import evaluate

    ctl = _load_control()
    monkeypatch.setattr(ctl, "make_policy", _factory)
    res = ctl.run_benchmark(SCEN, ["energy-switching"], ["continuous"], ["nominal", "gain_0.9"], progress=False)
    nominal = res["episodes"][("energy-switching", "continuous", "nominal")]
    gain = res["episodes"][("energy-switching", "continuous", "gain_0.9")]
    assert [e.final_distance for e in nominal] != [e.final_distance for e in gain]
    import gymnasium as gym

    env = gym.make("LorentzPendulum-v0", alpha_gain=0.9)
    doc, _ = evaluate(Feedback(env), SCEN, {"action_type": "continuous", "alpha_gain": 0.9}, optimal=False)
    assert [e["final_distance"] for e in doc["episodes"]] == [e.final_distance for e in gain]
    paper = next(e for e in nominal if e.name == "paper")
    assert paper.trajectory is not None and paper.trajectory["alpha"].size == paper.steps + 1


def test_bad_variant():
    ctl = _load_control()
    with pytest.raises(ValueError, match="unknown variants"):
        ctl.run_benchmark(SCEN, ["energy-switching"], ["continuous"], ["nominal", "wind"])


def test_cli_wrapper_lists_the_benchmark_options(capsys):
    from agents.cli import main

    with pytest.raises(SystemExit):
        main(["benchmark", "--help"])
    text = capsys.readouterr().out
    assert "--quick" in text and "--variants" in text


def test_interrupted_benchmark_resumes_from_its_partial_episodes(tmp_path, monkeypatch):
    ctl = _load_control()
    calls = {"n": 0}

    class Flaky(Feedback):
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            calls["n"] += 1
            if calls["n"] == 700:  # a Ctrl-C in mid-benchmark, after some runs finished
                raise KeyboardInterrupt
            return super().predict(observation, state, episode_start, deterministic)

    monkeypatch.setattr(ctl, "make_policy", lambda name, env: Flaky(env))
    f = save_scenarios(tmp_path / "s.json", SCEN)
    argv = ["--scenarios", str(f), "--variants", "R_1.1", "--no-progress", "--no-figures", "--no-optimal"]
    argv += ["--policies", "energy-switching", "paper-switching"]
    out = tmp_path / "res"
    with pytest.raises(KeyboardInterrupt):
        ctl.main([*argv, "--out-dir", str(out)])
    kept = list((out / ".partial").glob("*.jsonl"))
    assert kept and not (out / "control.json").exists()
    monkeypatch.setattr(ctl, "make_policy", lambda name, env: Feedback(env))
    assert ctl.main([*argv, "--out-dir", str(out)]) == 0
    assert not (out / ".partial").exists()
    fresh = tmp_path / "fresh"
    assert ctl.main([*argv, "--out-dir", str(fresh)]) == 0
    for name in ("energy-switching", "paper-switching"):
        for at in ("continuous", "discrete"):
            a = json.loads((out / f"control-{name}-{at}.json").read_text())
            b = json.loads((fresh / f"control-{name}-{at}.json").read_text())
            assert a["episodes"] == b["episodes"]
    ra = json.loads((out / "control-robustness.json").read_text())
    rb = json.loads((fresh / "control-robustness.json").read_text())
    assert ra == rb


def test_learned_rows_get_the_seed_spread_of_the_learning_report(tmp_path):
    import json

    from agents.benchmark import load_learning_results, seed_spread_table

    row = {
        "algo": "ppo",
        "action_type": "discrete",
        "seeds": [0, 1, 2],
        "selected_success": {
            "mean": 0.9,
            "mean_ci": [0.85, 0.95],
            "iqm": 0.91,
            "iqm_ci": [0.8, 0.97],
            "scores": [0.9, 0.95, 0.85],
        },
    }
    good = tmp_path / "learning.json"
    good.write_text(json.dumps({"rows": [row]}))
    rows = load_learning_results(good)
    result = {
        "runs": {
            "ppo/discrete": {"nominal": {"success_rate": 0.5}},
            "optimal/discrete": {"nominal": {"success_rate": 1}},
        }
    }
    table = seed_spread_table(result, rows)
    assert "| ppo | discrete | 50% | 3 | 90.0% [85.0, 95.0] | 91.0% [80.0, 97.0] | 90, 95, 85 |" in table
    assert "optimal" not in table  # analytic rows have no seeds
    bad = tmp_path / "bad.json"
    for doc in ({"rows": [dict(row, seeds=[0])]}, {"runs": []}, "[1, 2"):
        bad.write_text(doc if isinstance(doc, str) else json.dumps(doc))
        with pytest.raises(ValueError, match="--learning-results"):
            load_learning_results(bad)


def test_sim_to_real_section_reads_the_sim_to_real_results(tmp_path):
    import json

    from agents.sim_to_real_report import load_sim_to_real, pairs, success_table

    def summary(k: int) -> dict:
        return {"summary": {"successes": k, "episodes": 4, "in_plane_successes": k + 1}}

    doc = {
        "plants": ["planar", "3d-9.5"],
        "runs": {"optimal/discrete/planar": summary(3), "optimal/discrete/3d-9.5": summary(0)},
    }
    path = tmp_path / "s2r.json"
    path.write_text(json.dumps(doc))
    loaded = load_sim_to_real(path)
    table = success_table(loaded["runs"], loaded["plants"], pairs(loaded["runs"]))
    assert table[0] == "| policy | action | planar v0 | 3-D 9.5° |"
    assert table[2] == "| optimal | discrete | 3/4 (4) | 0/4 (1) |"
    del doc["runs"]["optimal/discrete/3d-9.5"]
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="no summary for optimal/discrete/3d-9.5"):
        load_sim_to_real(path)
