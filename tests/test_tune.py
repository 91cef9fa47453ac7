"""lorentz-gym tune / sweep on Optuna: embedded storage, two workers, a killed worker, export round trip."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _benchmark_scripts import load_benchmark

optuna = pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parent.parent
TINY = ["--eval-episodes", "2", "--hp", "n_envs=4", "--hp", "n_steps=64", "--hp", "batch_size=128"]
TINY += ["--hp", "n_epochs=1", "--hp", "imitation=null"]  # no DP demonstrations (the continuous entry's imitation)


def _cli(args: list[str], cwd: Path, **kw) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "agents.cli", *args]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, **kw)


def _trials(url: str, name: str) -> list:
    return optuna.load_study(study_name=name, storage=url).get_trials(deepcopy=False)


def _learning():
    return load_benchmark("learning")


def test_tiny_study_embedded_storage_and_export_round_trip(tmp_path, monkeypatch):
    from agents.cli import main
    from agents.learned import trained_paths

    monkeypatch.chdir(tmp_path)
    argv = ["tune", "--algo", "ppo", "--action-type", "discrete", "--trials", "2", "--timesteps", "512"]
    argv += ["--eval-freq", "256", *TINY, "--export", "best.yml"]
    assert main(argv) == 0
    db = tmp_path / "runs" / "tune" / "ppo-discrete.db"
    assert db.is_file()
    trials = _trials(f"sqlite:///{db}", "ppo-discrete")
    states = [t.state for t in trials]
    assert len(trials) == 2 and all(
        s in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED) for s in states
    )
    assert all(t.intermediate_values for t in trials)  # the periodic evaluations were reported (pruning input)
    text = (tmp_path / "best.yml").read_text()
    assert text.startswith("# best trial") and "LorentzPendulumDiscrete-v0:" in text
    # the export is read unchanged by train --hyperparams
    out = tmp_path / "trained"
    argv = ["train", "--algo", "ppo", "--action-type", "discrete", "--hyperparams", "best.yml", "--timesteps", "512"]
    argv += [
        "--eval-freq",
        "512",
        "--eval-episodes",
        "2",
        "--final-episodes",
        "2",
        "--out",
        str(out),
        "--no-progress-bar",
    ]
    assert main(argv) == 0
    assert trained_paths("ppo", "discrete", out)["manifest"].is_file()


def test_seeds_per_trial_averages_the_objective(tmp_path, monkeypatch):
    from agents.cli import main

    monkeypatch.chdir(tmp_path)
    argv = ["tune", "--algo", "ppo", "--action-type", "discrete", "--trials", "1", "--timesteps", "512"]
    argv += ["--eval-freq", "256", "--seeds-per-trial", "2", *TINY, "--study", "two-seeds"]
    assert main(argv) == 0
    (trial,) = _trials(f"sqlite:///{tmp_path / 'runs' / 'tune' / 'two-seeds.db'}", "two-seeds")
    assert trial.user_attrs["seeds"] == [0, 1]
    values = trial.user_attrs["seed_values"]
    assert len(values) == 2 and trial.value == pytest.approx(sum(values) / 2)
    assert len(trial.intermediate_values) == 4  # 2 evaluations per seed, reported as one sequence
    for seed in (0, 1):  # each seed trained and wrote its own run
        assert (tmp_path / "runs" / "tune" / "trials" / "two-seeds-0" / f"s{seed}").is_dir()
    assert main([*argv[:-2], "--seeds-per-trial", "0", "--study", "bad"]) == 2


def test_two_workers_share_one_storage(tmp_path):
    url = f"sqlite:///{tmp_path / 'shared.db'}"
    args = ["tune", "--algo", "ppo", "--action-type", "continuous", "--trials", "4", "--timesteps", "512"]
    args += ["--eval-freq", "256", "--storage", url, "--study", "shared", *TINY]
    # create the study first so the two workers do not race on the schema
    optuna.create_study(study_name="shared", storage=url, direction="maximize")
    workers = [_cli(args, tmp_path) for _ in range(2)]
    for w in workers:
        _, err = w.communicate(timeout=400)
        assert w.returncode == 0, err[-2000:]
    trials = _trials(url, "shared")
    finished = [t for t in trials if t.state.is_finished() and t.state != optuna.trial.TrialState.FAIL]
    assert 4 <= len(finished) <= 5  # two workers racing at the very end may start one extra
    assert len({t.number for t in trials}) == len(trials)
    assert len({tuple(sorted(t.params.items())) for t in finished}) == len(finished)  # no trial run twice
    assert not [t for t in trials if t.state == optuna.trial.TrialState.RUNNING]


def test_killed_worker_trial_marked_failed_and_study_completes(tmp_path):
    url = f"sqlite:///{tmp_path / 'kill.db'}"
    common = ["--algo", "ppo", "--action-type", "continuous", "--storage", url, "--study", "kill", "--heartbeat", "1"]
    optuna.create_study(study_name="kill", storage=url, direction="maximize")
    slow = _cli(["tune", *common, "--trials", "1", "--timesteps", "5000000", *TINY], tmp_path, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        if any(t.state == optuna.trial.TrialState.RUNNING for t in _trials(url, "kill")):
            break
        time.sleep(0.5)
    else:
        slow.kill()
        pytest.fail("the first worker never started a trial")
    time.sleep(2)
    os.kill(slow.pid, signal.SIGKILL)
    slow.communicate(timeout=30)
    time.sleep(3)  # past the grace period (2 heartbeats)
    fast = _cli(["tune", *common, "--trials", "1", "--timesteps", "512", "--eval-freq", "256", *TINY], tmp_path)
    _, err = fast.communicate(timeout=300)
    assert fast.returncode == 0, err[-2000:]
    trials = _trials(url, "kill")
    states = [t.state for t in trials]
    assert optuna.trial.TrialState.FAIL in states  # the killed worker's trial
    assert states.count(optuna.trial.TrialState.COMPLETE) + states.count(optuna.trial.TrialState.PRUNED) >= 1
    assert optuna.trial.TrialState.RUNNING not in states


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--storage", "not a url"], "--storage must be a URL"),
        (["--storage", "nosuchdb://x/y"], "cannot open it"),
        (["--timesteps", "0"], "--timesteps must be an integer >= 1"),
        (["--enqueue", "{bad"], "--enqueue must be JSON"),
        (["--enqueue", "[1, 2]"], "--enqueue must be a JSON object"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, monkeypatch, capsys, argv, message):
    from agents.cli import main

    monkeypatch.chdir(tmp_path)
    base = ["tune", "--algo", "ppo", "--action-type", "continuous", "--trials", "1", "--timesteps", "512"]
    assert main([*base, *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--timesteps", "0"], "--timesteps must be an integer >= 1, got 0"),
        (["--jobs", "0"], "--jobs must be an integer >= 1, got 0"),
        (["--eval-freq", "-1"], "--eval-freq must be an integer >= 1, got -1"),
        (["--eval-episodes", "0"], "--eval-episodes must be an integer >= 1, got 0"),
    ],
)
def test_sweep_bad_numbers_fail_before_the_study_opens(tmp_path, monkeypatch, capsys, argv, message):
    from agents.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--algo", "ppo", "--action-type", "discrete", "--seeds", "0", *argv]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [f"lorentz-gym sweep: error: {message}"]
    assert not (tmp_path / "runs").exists()  # no storage, no trial directory


def test_unknown_algorithm_and_pair(tmp_path, monkeypatch, capsys):
    from agents.cli import main

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(["tune", "--algo", "ddpg", "--action-type", "continuous", "--trials", "1", "--timesteps", "512"])
    assert exc.value.code == 2
    assert main(["tune", "--algo", "dqn", "--action-type", "continuous", "--trials", "1", "--timesteps", "512"]) == 2
    assert "supports ['discrete']" in capsys.readouterr().err


def test_search_spaces_cover_every_algorithm():
    from agents.hyperparams.search_spaces import SEARCH_SPACES, suggest
    from agents.learned import ALGOS

    assert set(SEARCH_SPACES) == set(ALGOS)
    for algo, types in ALGOS.items():
        for action_type in types:
            study = optuna.create_study()
            trial = study.ask()
            params = suggest(algo, trial, action_type)
            assert "learning_rate" in params and "gamma" in params and "policy_kwargs" in params
    with pytest.raises(ValueError, match="algo must be one of"):
        suggest("ddpg", None, "continuous")


def test_sweep_one_trial_per_seed(tmp_path, monkeypatch):
    from agents.cli import main

    monkeypatch.chdir(tmp_path)
    url = f"sqlite:///{tmp_path / 'sweep.db'}"
    argv = ["sweep", "--algo", "ppo", "--action-type", "discrete", "--seeds", "0-1", "--timesteps", "512"]
    argv += ["--eval-freq", "256", "--storage", url, "--study", "sw", "--hp", "n_envs=4", "--hp", "n_steps=64"]
    assert main(argv) == 0
    trials = _trials(url, "sw")
    assert sorted(t.params["seed"] for t in trials) == [0, 1]
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert main(argv) == 0  # rerun: both seeds are done, nothing runs twice
    assert len(_trials(url, "sw")) == 2


def test_sweep_points_feed_the_learning_curve_report(tmp_path, monkeypatch):
    """A sweep's trials carry learning-curve points on the curve draw, and benchmarks/learning.py imports them."""

    from agents.cli import main
    from agents.learned_eval import CURVE_EVAL_SEED

    monkeypatch.chdir(tmp_path)
    url = f"sqlite:///{tmp_path / 'sweep.db'}"
    argv = ["sweep", "--algo", "ppo", "--action-type", "continuous", "--seeds", "3,5", "--timesteps", "512"]
    argv += ["--eval-freq", "256", "--eval-episodes", "3", "--storage", url, "--study", "sw"]
    argv += ["--hp", "n_envs=4", "--hp", "n_steps=64", "--hp", "imitation=null"]
    assert main(argv) == 0
    learning = _learning()
    runs = learning.import_sweep("sw", url, tmp_path / "runs")
    assert [r["seed"] for r in runs] == [3, 5]
    for r in runs:
        assert r["algo"] == "ppo" and r["action_type"] == "continuous"
        assert r["curve_eval"] == {"seed": CURVE_EVAL_SEED, "n_episodes": 3}
        assert [p["timesteps"] for p in r["points"]] == sorted(p["timesteps"] for p in r["points"])
        assert r["points"][-1]["timesteps"] == r["timesteps_trained"] >= 512
        assert r["selected"] in r["points"]
        assert all(len(p["capture_time_s"]) == 3 and 0.0 <= p["success_rate"] <= 1.0 for p in r["points"])
    groups = learning.collect(tmp_path / "runs")
    assert list(groups) == [("ppo", "continuous")] and [r["seed"] for r in groups["ppo", "continuous"]] == [3, 5]
    with pytest.raises(ValueError, match="no study"):
        learning.import_sweep("nope", url, tmp_path / "runs")


def test_enqueued_trial_runs_first_with_its_values(tmp_path, monkeypatch):
    """--enqueue: the given parameters are trial 0's, and a dot-less float (1e-08) reaches the trainer as a float."""
    from agents.cli import main

    monkeypatch.chdir(tmp_path)
    url = f"sqlite:///{tmp_path / 'q.db'}"
    argv = ["tune", "--algo", "ppo", "--action-type", "continuous", "--trials", "1", "--timesteps", "512"]
    argv += ["--eval-freq", "256", *TINY, "--storage", url, "--study", "q"]
    argv += ["--enqueue", '{"ent_coef": 1e-08, "gamma": 0.995, "net_width": 64}']
    assert main(argv) == 0
    (trial,) = _trials(url, "q")
    assert trial.state == optuna.trial.TrialState.COMPLETE
    assert trial.params["ent_coef"] == 1e-08 and trial.params["gamma"] == 0.995
    assert trial.user_attrs["hyperparams"]["ent_coef"] == 1e-08


def test_override_text_reads_back_as_the_value():
    from agents.learned_hparams import parse_override
    from agents.tune import _as_override

    for value in (1e-08, 2.5e-07, 1e20, 0.001, 3, "lin_1e-3", True):
        key, back = parse_override(_as_override("k", value))
        assert key == "k" and back == value and type(back) is type(value)


def test_keep_previous_carries_only_the_groups_not_rerun(tmp_path):
    import json

    learning = _learning()

    def run(algo, action_type, seed, success):
        point = {"timesteps": 10, "train_wall_time_s": 1.0, "success_rate": success, "capture_time_s": [None]}
        return {"algo": algo, "action_type": action_type, "seed": seed, "points": [point], "selected": point}

    previous = tmp_path / "learning.json"
    old = {"ppo-continuous": [run("ppo", "continuous", 0, 0.5)], "sac-continuous": [run("sac", "continuous", 0, 0.9)]}
    previous.write_text(json.dumps({"runs": old}))
    runs_dir = tmp_path / "runs"
    (runs_dir / "ppo-continuous" / "s0").mkdir(parents=True)
    (runs_dir / "ppo-continuous" / "s0" / "curve.json").write_text(json.dumps(run("ppo", "continuous", 0, 0.97)))
    assert learning.carry_previous(previous, runs_dir) == ["sac-continuous"]
    groups = learning.collect(runs_dir)
    assert groups["ppo", "continuous"][0]["points"][0]["success_rate"] == 0.97  # the new run, not the old one
    assert groups["sac", "continuous"][0]["points"][0]["success_rate"] == 0.9


def test_learning_report_lists_the_failed_episodes_most_failed_first():
    import math

    learning = _learning()
    from lorentz_gym import SatelliteParams

    w0 = SatelliteParams().omega0
    starts = [[0.1, 0.0, 3.0], [3.1, w0, 6.2], [1.0, -2 * w0, 1.5]]
    runs = [
        {"seed": 0, "selected": {"capture_time_s": [None, 900.0, None]}},
        {"seed": 1, "selected": {"capture_time_s": [600.0, 800.0, None]}},
    ]
    out = learning.failures(runs, starts, [1000.0, 500.0, None])
    assert [f["episode"] for f in out] == [2, 0]  # episode 2 fails on both seeds, 0 on one, 1 on none
    assert out[0]["failed_seeds"] == [0, 1] and out[0]["optimal_time_s"] is None
    assert math.isclose(out[0]["rate_over_omega0"], -2.0) and math.isclose(out[1]["angle_to_go"], 2.9)


def test_learning_figure_draws_runs_that_never_succeed(tmp_path):
    """A group whose every checkpoint fails has no capture ratio to draw; the log-step axes still get
    limits from the steps (the figure failed with "Data cannot be log-scaled" before)."""

    learning = _learning()
    points = [
        {"timesteps": n, "train_wall_time_s": n / 1e3, "success_rate": 0.0, "median_capture_over_optimal": None}
        for n in (10_000, 20_000)
    ]
    path = tmp_path / "curves.png"
    learning._figure({("a2c", "continuous"): [{"points": points}]}, path)
    assert path.stat().st_size > 1000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--curve-episodes", "0"], "--curve-episodes must be an integer >= 1, got 0"),
        (["--eval-freq", "-5"], "--eval-freq must be an integer >= 1, got -5"),
        (["--timesteps", "0"], "--timesteps must be an integer >= 1, got 0"),
        (["--env-kwargs", "[1]"], "--env-kwargs must be a JSON object, got '[1]'"),
        (["--env-kwargs", '{"action_type": "discrete"}'], "--env-kwargs: give the action type with --action-types"),
    ],
)
def test_learning_bad_numbers_fail_before_any_training(tmp_path, monkeypatch, capsys, argv, message):

    import agents.train

    learning = _learning()
    monkeypatch.setattr(agents.train, "train", lambda *a, **k: pytest.fail("training started"))
    runs = tmp_path / "runs"
    assert learning.main(["--seeds", "0", "--runs-dir", str(runs), "--out", str(tmp_path / "out"), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"benchmarks/learning.py: error: {message}")
    assert not (runs / "ppo-continuous").exists()


def test_learning_env_kwargs_reach_the_training_env_only(tmp_path, monkeypatch):
    """``--env-kwargs`` go to the trainer's env; the curve draw keeps the default env; curve.json records them."""
    import agents.train

    learning = _learning()
    seen = {}

    def fake_train(action_type, **kw):
        seen.update(kw)
        kw["out_dir"].mkdir(parents=True)  # as the trainer does
        row = {"timesteps": 10, "train_wall_time_s": 1.0, "success_rate": 0.5}
        kw["on_eval"](row, lambda obs: np.zeros((len(obs), 1), dtype=np.float32))
        return {
            "best_checkpoint": {"timesteps": 10},
            "timesteps_trained": 10,
            "train_wall_time_s": 1.0,
            "steps_per_second": 10.0,
            "n_envs": 1,
            "hyperparams": {},
            "final_eval": {},
            "machine": {},
        }

    monkeypatch.setattr(agents.train, "train", fake_train)

    def fake_curve(predict, kw, n, seed):
        seen["curve"] = kw
        return {"success_rate": 0.0, "capture_time_s": []}

    monkeypatch.setattr(learning, "evaluate_policy_success", fake_curve)
    weights = {"reward_weights": {"charge": 0.0}}
    r = learning.run_one("ppo", "continuous", 0, tmp_path, 10, 10, 2, [], weights)
    assert seen["env_kwargs"] == weights and seen["curve"] == {"action_type": "continuous"}
    assert r["train_env_kwargs"] == weights
    assert json.loads((tmp_path / "ppo-continuous" / "s0" / "curve.json").read_text())["train_env_kwargs"] == weights


def test_learning_report_says_which_runs_had_the_dps_demonstrations():
    learning = _learning()
    demo = {"imitation": {"env_steps": 204_800, "wall_time_s": 5.2}}
    groups = {
        ("ppo", "continuous"): [demo, {**demo, "imitation": {"env_steps": 204_800, "wall_time_s": 6.0}}, {}],
        ("ppo", "discrete"): [{}, {"imitation": None}],
    }
    (line,) = learning.demonstration_notes(groups)
    assert line.startswith("* **ppo continuous** is PPO with the DP's demonstrations")
    assert "204,800 env steps" in line and "5, 6 s of warm start" in line and "(2 of the 3 runs)" in line
    assert learning.demonstration_notes({("ppo", "discrete"): [{}]}) == []
