"""Scenario files: format, validation errors, generators and the shipped suites."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import agents.scenarios
import lorentz_gym  # noqa: F401
from agents.cli import main
from agents.scenarios import (
    PAPER_SCENARIO,
    STANDARD_SEED,
    Scenario,
    draw_scenarios,
    hard_scenarios,
    load_scenarios,
    quick_suite,
    save_scenarios,
    standard_suite,
    validate_scenarios,
)
from lorentz_gym.physics import SatelliteParams

OMEGA0 = SatelliteParams().omega0
GOOD = {"name": "a", "theta": 1.0, "theta_dot": 0.0, "target": 2.0}


def _write(tmp_path, doc, raw: str | None = None):
    p = tmp_path / "s.json"
    p.write_text(raw if raw is not None else json.dumps(doc))
    return p


def test_round_trip_and_extra_keys_ignored(tmp_path):
    doc = {"comment": "x", "scenarios": [dict(GOOD, kind="hard", extra=[1, 2]), {**GOOD, "name": "b", "theta": 3}]}
    scs = load_scenarios(_write(tmp_path, doc))
    assert [s.name for s in scs] == ["a", "b"]
    assert scs[1].theta == 3.0 and isinstance(scs[1].theta, float)
    assert scs[0].kind == "hard"
    assert scs[0].reset_options() == {"theta": 1.0, "theta_dot": 0.0, "target": 2.0}
    out = save_scenarios(tmp_path / "o.json", scs, {"seed": 1}, omega0=OMEGA0)
    assert load_scenarios(out) == scs


@pytest.mark.parametrize("key", ["name", "theta", "theta_dot", "target"])
def test_missing_key_names_scenario_and_key(tmp_path, key):
    bad = {k: v for k, v in {**GOOD, "name": "second-one"}.items() if k != key}
    p = _write(tmp_path, {"scenarios": [GOOD, bad]})
    with pytest.raises(ValueError) as ei:
        load_scenarios(p)
    msg = str(ei.value)
    assert "scenario #1" in msg and repr(key) in msg and str(p) in msg
    if key != "name":
        assert "'second-one'" in msg


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
@pytest.mark.parametrize("key", ["theta", "theta_dot", "target"])
def test_non_finite_value_names_scenario_and_key(tmp_path, key, literal):
    entry = json.dumps({**GOOD, "name": "bad-start"}).replace(f'"{key}": {GOOD[key]}', f'"{key}": {literal}')
    p = _write(tmp_path, None, raw='{"scenarios": [' + json.dumps(GOOD) + ", " + entry + "]}")
    with pytest.raises(ValueError, match=rf"scenario #1 \('bad-start'\).*'{key}'.*finite"):
        load_scenarios(p)


@pytest.mark.parametrize(
    ("doc", "pattern"),
    [
        ({"cases": []}, "missing top-level key 'scenarios'"),
        ({"scenarios": []}, "empty"),
        ({"scenarios": {"a": 1}}, "must be a list"),
        ({"scenarios": [GOOD, 3]}, "scenario #1 must be an object"),
        ({"scenarios": [{**GOOD, "theta": "1.0"}]}, r"scenario #0 \('a'\).*'theta' must be a real number"),
        ({"scenarios": [{**GOOD, "theta_dot": True}]}, "'theta_dot' must be a real number"),
        ({"scenarios": [{**GOOD, "name": ""}]}, "'name' must be a non-empty string"),
        ({"scenarios": [GOOD, GOOD]}, r"scenario #1 \('a'\).*duplicates scenario #0"),
    ],
)
def test_bad_documents(tmp_path, doc, pattern):
    with pytest.raises(ValueError, match=pattern):
        load_scenarios(_write(tmp_path, doc))


def test_unreadable_and_invalid_json(tmp_path):
    with pytest.raises(ValueError, match="cannot be read"):
        load_scenarios(tmp_path / "nope.json")
    with pytest.raises(ValueError, match="not valid JSON"):
        load_scenarios(_write(tmp_path, None, raw="{scenarios: ["))


def test_draws_are_the_env_default_distribution():
    scs = draw_scenarios(5, 123)
    env = gym.make("LorentzPendulum-v0")
    for i, s in enumerate(scs):
        _, info = env.reset(seed=123 if i == 0 else None)
        assert (s.theta, s.theta_dot, s.target) == (info["theta"], info["theta_dot"], info["target"])
        assert s.name == f"draw-{i:03d}" and s.kind == "draw"
    assert draw_scenarios(5, 123) == scs and draw_scenarios(5, 124) != scs
    many = draw_scenarios(300, 7)
    th = np.array([s.theta for s in many])
    rate = np.array([s.theta_dot for s in many]) / OMEGA0
    tg = np.array([s.target for s in many])
    assert th.min() >= 0 and th.max() < 2 * math.pi and tg.min() >= 0 and tg.max() < 2 * math.pi
    assert np.abs(rate).max() <= 2.0 and np.abs(rate).max() > 1.9
    with pytest.raises(ValueError, match="n must be"):
        draw_scenarios(0, 1)
    with pytest.raises(ValueError, match="seed must be"):
        draw_scenarios(3, -1)


def test_standard_suite_contents():
    scs = standard_suite()
    assert scs[0] == PAPER_SCENARIO == Scenario("paper", math.pi, 0.0015, 5 * math.pi / 3, "paper")
    names = [s.name for s in scs]
    assert len(set(names)) == len(names)
    draws = [s for s in scs if s.kind == "draw"]
    assert len(draws) == 100 and draws == draw_scenarios(100, STANDARD_SEED)
    hard = hard_scenarios()
    targets = [s.target for s in hard]
    for special in (0.0, math.pi / 2, math.pi):
        assert any(t == special for t in targets)  # at
        assert any(0 < abs(t - special) <= 0.06 or abs(t - 2 * math.pi) <= 0.06 for t in targets)  # near
    assert any(s.theta == 0.0 and s.theta_dot == 0.0 for s in hard)
    assert any(s.theta == math.pi and s.theta_dot == 0.0 for s in hard)
    assert max(abs(s.theta_dot) for s in hard) / OMEGA0 >= 5.0
    quick = quick_suite()
    assert {s.name for s in quick} <= set(names) and len(quick) < 20
    by_name = {s.name: s for s in scs}
    assert all(by_name[s.name] == s for s in quick)


def test_shipped_suites_are_what_the_generator_writes(tmp_path):
    for suite in ("standard", "quick"):
        shipped = json.loads((Path(agents.scenarios.__file__).parent / "scenarios_data" / f"{suite}.json").read_text())
        cmd = shipped["generator"]["command"].split()
        assert cmd[:2] == ["lorentz-gym", "scenarios"]
        out = tmp_path / f"{suite}.json"
        argv = cmd[1:]
        argv[argv.index("--out") + 1] = str(out)
        assert main(argv) == 0
        fresh = json.loads(out.read_text())
        assert fresh["scenarios"] == shipped["scenarios"]


def test_generator_cli_draws_and_check(tmp_path, capsys):
    out = tmp_path / "d.json"
    assert main(["scenarios", "--n", "4", "--seed", "9", "--out", str(out), "--env-kwargs", '{"target": 1.0}']) == 0
    scs = load_scenarios(out)
    assert len(scs) == 4 and all(s.target == 1.0 for s in scs)
    assert scs == draw_scenarios(4, 9, {"target": 1.0})
    assert main(["scenarios", "--check", str(out)]) == 0
    assert "4 valid scenarios" in capsys.readouterr().out
    with pytest.raises(ValueError, match="missing key 'target'"):
        validate_scenarios({"scenarios": [{"name": "x", "theta": 0, "theta_dot": 0}]})
