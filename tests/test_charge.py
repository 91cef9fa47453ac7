"""Charge realism (lorentz_gym.charge): alpha <-> q/m <-> charge <-> sphere potential <-> current."""

from __future__ import annotations

import math

import pytest

from lorentz_gym import charge
from lorentz_gym.physics import SatelliteParams

P = SatelliteParams()


def test_alpha_one_is_the_papers_specific_charge():
    assert charge.specific_charge(1.0) == pytest.approx(3.15e-5, abs=0.005e-5)  # section 5.3
    assert charge.specific_charge(-2.0) == pytest.approx(2.0 * charge.specific_charge(1.0))
    assert charge.charge_per_end(1.0) == pytest.approx(25.0 * charge.specific_charge(1.0))
    assert charge.alpha_for_specific_charge(charge.specific_charge(0.3)) == pytest.approx(0.3)
    # the same mapping as the env's info["q_over_m"]
    assert charge.specific_charge(1.7, P) == pytest.approx(abs(P.alpha_to_q_over_m(1.7)), rel=1e-15)


def test_sphere_potential():
    # an isolated sphere: V = q / (4 pi eps0 r); 1 C on 1 m is 8.988e9 V (Coulomb's constant)
    assert charge.sphere_potential(1.0, 1.0) == pytest.approx(8.9875517923e9, rel=1e-10)
    assert charge.sphere_capacitance(0.5) == pytest.approx(4 * math.pi * charge.EPSILON_0 * 0.5)
    # the figures: alpha = 1 about 14 MV, alpha = 3 about 43 MV on a 0.5 m sphere
    assert charge.sphere_potential(charge.charge_per_end(1.0), 0.5) == pytest.approx(14.2e6, rel=0.01)
    assert charge.sphere_potential(charge.charge_per_end(3.0), 0.5) == pytest.approx(42.5e6, rel=0.01)


def test_switching_current():
    q1 = charge.charge_per_end(1.0)
    assert charge.switching_current(0.0, 1.0, 30.0) == pytest.approx(q1 / 30.0)
    assert charge.switching_current(-1.0, 1.0, 30.0) == pytest.approx(2 * q1 / 30.0)
    assert charge.switching_current(3.0, -1.0, 10.0) == pytest.approx(4 * q1 / 10.0)


def test_table_and_markdown():
    rows = charge.charge_table((0.3, 1.0), radius=0.5, switch_time=30.0)
    assert [r["alpha"] for r in rows] == [0.3, 1.0]
    assert rows[1]["charge_per_end_C"] == pytest.approx(7.88e-4, rel=1e-3)
    text = charge.format_charge_table(rows)
    assert text.count("\n| ") == 2 and "0.788" in text and "14.2" in text
    # the paper's feasible 1e-6 C/kg is alpha ~ 0.03
    assert "0.032" in text


def test_cli(capsys):
    assert charge.main(["--alphas", "1,3", "--radius", "0.5"]) == 0
    assert "42.5" in capsys.readouterr().out
    assert charge.main(["--radius", "0"]) == 2
    err = capsys.readouterr().err
    assert "radius" in err and err.count("\n") == 1


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: charge.sphere_potential(1.0, -1.0), "radius"),
        (lambda: charge.switching_current(0.0, 1.0, 0.0), "switch_time"),
        (lambda: charge.specific_charge(float("nan")), "alpha"),
        (lambda: charge.specific_charge(True), "alpha"),
        (lambda: charge.charge_table((1.0,), radius=float("inf")), "radius"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def _table_block(text: str) -> str | None:
    """The charge table in ``text`` (from its header line to the note that ends it), dedented; None if absent."""
    import textwrap

    lines = text.splitlines()
    head = next((i for i, line in enumerate(lines) if "| α | \\|q/m\\| (C/kg)" in line), None)
    if head is None:
        return None
    end = next(i for i in range(head, len(lines)) if "The paper's feasible" in lines[i])
    return textwrap.dedent("\n".join(lines[head : end + 1]))


def test_the_documented_tables_are_the_generated_one():
    from pathlib import Path

    generated = charge.format_charge_table(charge.charge_table())
    assert _table_block(charge.__doc__) == generated  # the physics docs: charge.py's docstring
    # the README shows the same table
    readme = Path(__file__).resolve().parents[1] / "README.md"
    if not readme.is_file():
        pytest.skip("README.md is not shipped with this install (the wheel)")
    block = _table_block(readme.read_text(encoding="utf-8"))
    assert block is not None, "README.md has no charge table (python -m lorentz_gym.charge prints it)"
    assert block == generated


def _low_charge_module():
    from _benchmark_scripts import load_benchmark

    return load_benchmark("low_charge")


def test_low_charge_holdable_targets():
    mod = _low_charge_module()
    assert mod.holdable(math.pi / 2, 0.3, 0.05) and mod.holdable(math.pi / 2 + 0.14, 0.3, 0.05)
    assert not mod.holdable(math.pi / 2 + 0.2, 0.3, 0.05)  # |2 cos| = 0.40 > 0.3
    assert mod.holdable(0.04, 0.3, 0.05) and mod.holdable(math.pi - 0.04, 0.3, 0.05)  # sit on a pole
    assert not mod.holdable(0.1, 0.3, 0.05) and not mod.holdable(5.0 * math.pi / 3.0, 0.3, 0.05)
    assert mod.holdable(5.0 * math.pi / 3.0, 3.0, 0.05)  # alpha* = -1 is allowed at the default alpha_max
    assert mod.env_kwargs("discrete")["alpha_levels"] == pytest.approx([-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3])


def test_low_charge_benchmark_runs_and_checks_its_arguments(tmp_path):
    import json

    from agents.scenarios import load_scenarios, scenarios_to_json

    mod = _low_charge_module()
    suite = tmp_path / "one.json"
    suite.write_text(json.dumps(scenarios_to_json([s for s in load_scenarios("quick") if s.name == "draw-004"])))
    out = tmp_path / "out"
    argv = ["--scenarios", str(suite), "--policies", "energy-switching", "--horizon-orbits", "1", "--out-dir", str(out)]
    assert mod.main(argv) == 0
    doc = json.loads((out / "low-charge.json").read_text())
    (t,) = doc["dp_min_time_s"]
    assert t is not None and doc["max_episode_steps"] == math.ceil(1.5 * t / 30.0)
    assert doc["holdable"] == [True]
    assert set(doc["runs"]) == {"energy-switching/continuous", "energy-switching/discrete"}
    for run in doc["runs"].values():
        assert run["episodes"][0]["steps"] == doc["max_episode_steps"] or run["episodes"][0]["terminated"]
    assert "| draw-004 |" in (out / "low-charge.md").read_text()
    assert mod.main(["--margin", "0.5", "--out-dir", str(out)]) == 2
    assert mod.main(["--policies", "nope", "--out-dir", str(out)]) == 2
