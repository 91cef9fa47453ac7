"""User errors on the command line: one line, exit 2, no traceback; outputs checked before the work; streaming."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

import agents.evaluate as ev
from agents.cli import console, main
from agents.outputs import EpisodeStream, check_output_file, partial_path, write_json
from agents.scenarios import Scenario, load_scenarios, save_scenarios

ROOT = Path(__file__).resolve().parents[1]


def _err(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err  # one line
    assert "Traceback" not in err[0]
    return err[0]


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if a policy is built (the checks must come before the work)."""

    def boom(*args, **kwargs):
        raise AssertionError("the work started before the arguments were checked")

    monkeypatch.setattr(ev, "make_policy", boom)


def _scen_file(tmp_path) -> Path:
    return save_scenarios(tmp_path / "s.json", [Scenario("a", 1.0, 0.001, 2.0), Scenario("b", 4.0, -0.001, 5.0)])


EVAL = ["evaluate", "--policy", "energy-switching", "--no-optimal", "--no-progress"]


def test_unknown_env_kwargs_key_is_one_line_exit_2(tmp_path, capsys, no_work):
    rc = console([*EVAL, "--n", "2", "--out", str(tmp_path / "r.json"), "--env-kwargs", '{"obs_nosie": 0.1}'])
    assert rc == 2
    line = _err(capsys)
    assert line.startswith("lorentz-gym evaluate: error: --env-kwargs")
    assert "obs_nosie" in line and "obs_noise" in line and "valid keys" in line
    with pytest.raises(ValueError, match="valid keys"):  # --debug shows the exception itself
        console([*EVAL, "--n", "2", "--out", str(tmp_path / "r.json"), "--env-kwargs", '{"x": 1}', "--debug"])


def test_console_script_prints_one_line(tmp_path):
    """The real entry point in a subprocess: stderr is one line, exit status 2."""
    bad = tmp_path / "latin1.json"
    bad.write_bytes('{"scenarios": [{"name": "caf\xe9"}]}'.encode("latin-1"))
    cmd = [sys.executable, "-m", "agents.cli", *EVAL, "--scenarios", str(bad), "--out", str(tmp_path / "r.json")]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr
    assert lines[0].startswith("lorentz-gym evaluate: error:") and str(bad) in lines[0] and "UTF-8" in lines[0]


def test_non_utf8_scenario_file_names_the_file(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_bytes(b'{"scenarios": [{"name": "\xff\xfe"}]}')
    with pytest.raises(ValueError, match=rf"{bad}.*not UTF-8"):
        load_scenarios(bad)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("theta_dot", 1e154, r"'theta_dot' = 1e\+154 is out of range: \|theta_dot\| <= 0.008094"),
        ("theta_dot", -0.0082, "out of range"),
        ("theta", 1e154, r"\|theta\| <= 1e\+06"),
        ("target", -2e6, r"\|target\| <= 1e\+06"),
        ("theta", "1" + "0" * 400, "must be finite"),  # a JSON integer beyond float range
    ],
)
def test_scenario_values_are_bounded(tmp_path, capsys, key, value, match):
    row = {"name": "x", "theta": 1.0, "theta_dot": 0.001, "target": 2.0}
    text = json.dumps({"scenarios": [row]}).replace(f'"{key}": {json.dumps(row[key])}', f'"{key}": {value}')
    f = tmp_path / "x.json"
    f.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_scenarios(f)
    assert console(["scenarios", "--check", str(f)]) == 2
    line = _err(capsys)
    assert line.startswith("lorentz-gym scenarios: error:") and key in line


def test_theta_dot_bound_follows_the_env(tmp_path):
    f = tmp_path / "fast.json"
    f.write_text(json.dumps({"scenarios": [{"name": "x", "theta": 1.0, "theta_dot": 0.0100, "target": 2.0}]}))
    with pytest.raises(ValueError, match="out of range"):
        main(["scenarios", "--check", str(f)])
    assert main(["scenarios", "--check", str(f), "--env-kwargs", '{"max_rate": 8}']) == 0


def test_shipped_suites_by_name(capsys):
    assert main(["scenarios", "--check", "standard"]) == 0
    assert main(["scenarios", "--check", "quick"]) == 0
    out = capsys.readouterr().out
    assert "agents/scenarios_data/standard.json: 119 valid" in out and "16 valid" in out


@pytest.mark.parametrize("case", ["directory", "under-a-file", "unwritable"])
def test_evaluate_out_is_checked_before_the_work(tmp_path, capsys, monkeypatch, no_work, case):
    f = _scen_file(tmp_path)
    if case == "directory":
        out = tmp_path / "adir"
        out.mkdir()
    elif case == "under-a-file":
        (tmp_path / "plain").write_text("x")
        out = tmp_path / "plain" / "sub" / "r.json"
    else:
        import agents.outputs

        out = tmp_path / "ro" / "r.json"

        def denied(*args, **kwargs):
            raise PermissionError(13, "Permission denied")

        monkeypatch.setattr(agents.outputs.tempfile, "NamedTemporaryFile", denied)
    assert console([*EVAL, "--scenarios", str(f), "--out", str(out)]) == 2
    line = _err(capsys)
    assert line.startswith("lorentz-gym evaluate: error: --out")
    assert {"directory": "is a folder", "under-a-file": "is a file", "unwritable": "not writable"}[case] in line


def test_benchmark_and_reproduce_outputs_are_checked_first(tmp_path, capsys, monkeypatch):
    import agents.benchmark

    monkeypatch.setattr(agents.benchmark, "load_scenarios", lambda *a, **k: pytest.fail("work started"))
    plain = tmp_path / "plain"
    plain.write_text("x")
    assert console(["benchmark", "--quick", "--out-dir", str(plain)]) == 2
    assert _err(capsys).startswith("lorentz-gym benchmark: error: --out-dir")
    assert console(["benchmark", "--quick", "--out-dir", str(plain / "sub")]) == 2
    assert "is a file" in _err(capsys)
    assert console(["reproduce", "--out", str(plain)]) == 2
    assert _err(capsys).startswith("lorentz-gym reproduce: error: --out")
    assert console(["scenarios", "--suite", "quick", "--out", str(plain / "q.json")]) == 2
    assert _err(capsys).startswith("lorentz-gym scenarios: error: --out")


@pytest.mark.parametrize("jobs", ["0", "-3", "17"])
def test_benchmark_jobs_out_of_range_is_one_line_exit_2(tmp_path, capsys, monkeypatch, jobs):
    import agents.benchmark

    monkeypatch.setattr(agents.benchmark, "load_scenarios", lambda *a, **k: pytest.fail("work started"))
    assert console(["benchmark", "--quick", "--jobs", jobs, "--out-dir", str(tmp_path / "out")]) == 2
    err = _err(capsys)
    assert err.startswith("lorentz-gym benchmark: error: --jobs must be between 1 and 16") and jobs in err
    assert "\n" not in err.strip() and not (tmp_path / "out").exists()


def test_huge_n_is_bounded(tmp_path, capsys, no_work):
    assert console([*EVAL, "--n", str(10**7), "--out", str(tmp_path / "r.json")]) == 2
    line = _err(capsys)
    assert "--n must be between 1 and 100,000" in line
    assert console(["scenarios", "--n", "0", "--out", str(tmp_path / "s.json")]) == 2
    assert "--n must be between" in _err(capsys)
    argv = [*EVAL, "--n", "2", "--max-episode-steps", str(10**9), "--out", str(tmp_path / "r.json")]
    assert console(argv) == 2
    assert "--max-episode-steps must be between 1 and 20,000" in _err(capsys)


def test_missing_scenario_file_is_one_line(tmp_path, capsys):
    assert console([*EVAL, "--scenarios", str(tmp_path / "nope.json"), "--out", str(tmp_path / "r.json")]) == 2
    line = _err(capsys)
    assert "nope.json" in line and "cannot be read" in line


def test_write_json_rejects_non_finite_with_its_place(tmp_path):
    with pytest.raises(ValueError, match=r"episodes\[1\]\.return"):
        write_json(tmp_path / "x.json", {"episodes": [{"return": 1.0}, {"return": math.inf}]})
    assert not (tmp_path / "x.json").exists() and not list(tmp_path.iterdir())
    assert check_output_file(tmp_path / "new" / "r.json") == tmp_path / "new" / "r.json"


def test_many_distinct_dp_targets_warn(monkeypatch):
    class Fake:
        def min_time(self, theta, theta_dot, target):
            return 1.0

    scs = [Scenario(f"s{i}", 1.0, 0.001, 0.01 * i) for i in range(ev.MAX_DP_TARGETS_QUIET + 1)]
    with pytest.warns(RuntimeWarning, match="distinct targets"):
        ev.compute_optimal_times(scs, {}, Fake())


# -- streaming and resuming ------------------------------------------------------------------------
class Interrupting:
    """energy-switching, raising KeyboardInterrupt at the given predict call (a Ctrl-C mid-run)."""

    def __init__(self, env, stop_at: int | None) -> None:
        from agents.policies import make_policy

        self.inner = make_policy("energy-switching", env)
        self.calls, self.stop_at = 0, stop_at

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        if self.stop_at is not None and self.calls == self.stop_at:
            raise KeyboardInterrupt
        return self.inner.predict(obs, state=state, episode_start=episode_start, deterministic=deterministic)


def test_interrupted_evaluate_keeps_episodes_and_resumes(tmp_path, monkeypatch, capsys):
    scs = [Scenario(f"s{i}", 0.5 + 0.6 * i, 0.0005 * (-1) ** i, 0.3 + 0.8 * i) for i in range(5)]
    f = save_scenarios(tmp_path / "s.json", scs)
    out = tmp_path / "r.json"
    argv = ["evaluate", "--policy", "x", "--scenarios", str(f), "--out", str(out), "--no-optimal", "--no-progress"]
    argv += ["--rollout", "single", "--max-episode-steps", "30", "--env-kwargs", '{"obs_noise": 0.01}']
    made: list[Interrupting] = []

    def factory(stop_at):
        def make(name, env):
            made.append(Interrupting(env, stop_at))
            return made[-1]

        return make

    monkeypatch.setattr(ev, "make_policy", factory(2 * 30 + 10))  # Ctrl-C during the third episode
    assert console(argv) == 130
    assert "rerun the same command to resume" in capsys.readouterr().err
    stream = partial_path(out)
    assert not out.exists() and stream.exists()
    lines = stream.read_text().splitlines()
    assert len(lines) == 3 and "settings" in json.loads(lines[0])  # header + the two finished episodes
    # other settings: refused, the stream is kept
    monkeypatch.setattr(ev, "make_policy", factory(None))
    with pytest.raises(ValueError, match="other settings.*seed"):
        main([*argv, "--seed", "3"])
    assert stream.exists()
    # the same command resumes: only the three missing episodes run
    assert main(argv) == 0
    assert made[-1].calls == 3 * 30
    assert not stream.exists()
    resumed = json.loads(out.read_text())
    assert resumed["resumed_episodes"] == 2
    # identical to an uninterrupted run
    fresh_out = tmp_path / "fresh.json"
    assert main([*argv[:-2], "--env-kwargs", '{"obs_noise": 0.01}', "--out", str(fresh_out)]) == 0
    fresh = json.loads(fresh_out.read_text())
    assert resumed["episodes"] == fresh["episodes"]
    assert resumed["summary"]["success_rate"] == fresh["summary"]["success_rate"]


def test_stream_drops_a_torn_last_line(tmp_path):
    p = tmp_path / "s.jsonl"
    settings = {"a": 1}
    with EpisodeStream(p, settings, 3) as s:
        s.append(0, {"name": "x"})
    with open(p, "a") as fh:
        fh.write('{"i": 1, "episode": {"na')  # a crash in mid-write
    with EpisodeStream(p, settings, 3) as s:
        assert set(s.done) == {0}
        s.append(1, {"name": "y"})
    lines = p.read_text().splitlines()
    assert len(lines) == 3 and json.loads(lines[2])["i"] == 1
    with pytest.raises(ValueError, match="other settings"):
        EpisodeStream(p, {"a": 2}, 3)


def test_train_outputs_are_checked_before_training(tmp_path, capsys, monkeypatch):
    pytest.importorskip("stable_baselines3")
    import agents.train

    monkeypatch.setattr(agents.train, "run", lambda *a, **k: pytest.fail("training started"))
    plain = tmp_path / "plain"
    plain.write_text("x")
    assert console(["train", "--action-type", "discrete", "--out", str(plain / "ppo")]) == 2
    assert _err(capsys).startswith("lorentz-gym train: error: --out")
