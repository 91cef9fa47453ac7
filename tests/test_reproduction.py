"""Tests for agents.reproduction: the section 5.4 manoeuvre (scipy), the figures and the report writer.

The manoeuvre is checked against the paper's mathematics in lorentz_gym.paper (the crossing
angle, the curves' energies) and against the quadrature of the energy integral.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from agents.reproduction import figures, simulation
from agents.reproduction.figures import FIG_NUMBERS, phase_portrait_filename, plot_manoeuvre
from agents.reproduction.markdown import render_report_md
from agents.reproduction.simulation import simulate_manoeuvre
from lorentz_gym.paper import TABLE1_ALPHAS, section54
from lorentz_gym.physics import SatelliteParams

P = SatelliteParams()
R = P.R


# -- the manoeuvre ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def sims() -> tuple[dict, dict, dict]:
    s = section54()
    return s, simulate_manoeuvre(), simulate_manoeuvre(theta_switch=s["theta1_paper"])


def test_manoeuvre_with_exact_switching_reaches_the_target(sims: tuple[dict, dict, dict]) -> None:
    s, m, _ = sims
    assert m["switch_theta"] == pytest.approx(s["theta1"], abs=1e-10)
    assert m["switch_theta_dot"] == pytest.approx(s["rate_at_theta1"], rel=1e-8)
    assert m["switch_time_s"] == pytest.approx(simulation.arc_time(math.pi, s["theta1"], s["J3"], 3.0), rel=1e-8)
    assert abs(m["energy_after_switch"] - s["J_minus1"]) < 1e-9 * R
    assert m["closest_approach"] < 1e-2
    assert m["closest_approach_time_s"] > m["switch_time_s"]
    assert m["energy_drift_after"] < 1e-8
    # approach along the stable manifold of a saddle, then departure: not held
    assert m["stay_below"]["0.05"] > m["stay_below"]["0.01"] > 0.0
    assert not m["held"]
    assert "side" in m["exit"] and m["exit"]["d_at_end"] > 0.05


def test_manoeuvre_at_the_printed_theta1_misses(sims: tuple[dict, dict, dict]) -> None:
    s, m, mp = sims
    assert mp["switch_theta"] == pytest.approx(s["theta1_paper"], abs=1e-10)
    assert mp["switch_time_s"] == pytest.approx(simulation.arc_time(math.pi, s["theta1_paper"], s["J3"], 3.0), rel=1e-8)
    # switching there lands on J = J3 - (J3 + J-1) = -J-1 for alpha = -1, far from the target's level
    assert mp["energy_after_switch"] == pytest.approx(-s["J_minus1"], rel=1e-6)
    assert mp["closest_approach"] > 0.3 > 100 * m["closest_approach"]
    assert mp["stay_below"]["0.05"] == 0.0


def test_manoeuvre_closest_approach_shrinks_with_tolerance() -> None:
    coarse = simulate_manoeuvre(rtol=1e-8, atol=1e-11, n_samples=10)
    fine = simulate_manoeuvre(rtol=1e-11, atol=1e-14, n_samples=10)
    assert fine["closest_approach"] < coarse["closest_approach"] < 1e-2


def test_manoeuvre_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="theta_switch"):
        simulate_manoeuvre(theta_switch=6.0)
    with pytest.raises(ValueError, match="t_after"):
        simulate_manoeuvre(t_after=-1.0)


def test_plot_phase_portrait_any_alpha(tmp_path) -> None:  # noqa: ANN001
    path = figures.plot_phase_portrait(0.5, tmp_path / "p.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and 5_000 < len(data) < 150_000


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"theta_switch": math.pi}, r"theta_switch must be in \(3\.14159, 5\.23599\) rad"),
        ({"theta_switch": float("nan")}, r"theta_switch must be a finite real number"),
        ({"theta_switch": "4.0"}, "theta_switch"),
        ({"t_after": 0.0}, r"t_after must be in \(0, inf\) s"),
        ({"t_after": float("inf")}, "t_after must be a finite real number"),
        ({"rtol": 0.0}, "rtol"),
        ({"atol": -1e-15}, "atol"),
        ({"n_samples": 1}, r"n_samples must be an integer in \[2, inf\)"),
        ({"thresholds": ()}, "thresholds"),
        ({"thresholds": (0.05, float("nan"))}, "thresholds"),
        ({"params": {"r0": 7e6}}, "params"),
    ],
)
def test_manoeuvre_validates_every_argument(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        simulate_manoeuvre(**kwargs)


def test_arc_time_matches_the_event_time_and_validates(sims: tuple[dict, dict, dict]) -> None:
    s, m, _ = sims
    # the time is symmetric in the direction of the arc
    back = simulation.arc_time(s["theta1"], math.pi, s["J3"], 3.0)
    assert back == pytest.approx(m["switch_time_s"], rel=1e-8)
    with pytest.raises(ValueError, match="turning point"):
        simulation.arc_time(0.0, math.pi, s["J_minus1"], -1.0)
    for bad in ({"alpha": float("nan")}, {"J": float("inf")}, {"theta_to": None}):
        args = {"theta_from": math.pi, "theta_to": s["theta1"], "J": s["J3"], "alpha": 3.0} | bad
        with pytest.raises(ValueError, match=next(iter(bad))):
            simulation.arc_time(**args)


def test_plots_validate_their_input(tmp_path, sims: tuple[dict, dict, dict]) -> None:  # noqa: ANN001
    with pytest.raises(ValueError, match="alpha"):
        figures.plot_phase_portrait(float("nan"), tmp_path / "p.png")
    with pytest.raises(ValueError, match="rate_max"):
        figures.plot_phase_portrait(1.0, tmp_path / "p.png", rate_max=-1.0)
    with pytest.raises(ValueError, match=r"theta_over_pi\[1\]"):
        figures.plot_phase_portrait(1.0, tmp_path / "p.png", theta_over_pi=(1.0, 0.5))
    with pytest.raises(ValueError, match="dpi"):
        plot_manoeuvre(tmp_path / "m.png", sims[1], dpi=0)
    assert not list(tmp_path.iterdir())


def test_figure_names_follow_the_paper() -> None:
    assert [FIG_NUMBERS[a] for a in TABLE1_ALPHAS] == list(range(6, 13))
    assert phase_portrait_filename(3.0) == "fig06_phase_alpha_p3.png"
    assert phase_portrait_filename(0.0) == "fig09_phase_alpha_p0.png"
    assert phase_portrait_filename(-1.0) == "fig10_phase_alpha_m1.png"


def test_markdown_renders_the_committed_report() -> None:
    """render_report_md of the committed report.json is the committed report.md (the writer is pure)."""
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs" / "reproduction"
    report = json.loads((docs / "report.json").read_text())
    assert render_report_md(report) == (docs / "report.md").read_text()


def test_scalars_drop_the_trajectories(sims: tuple[dict, dict, dict]) -> None:
    from agents.reproduction.report import _scalars

    m = sims[1]
    sc = _scalars(m)
    assert {"t", "theta", "theta_dot", "alpha"}.isdisjoint(sc)
    assert all(not isinstance(v, np.ndarray) for v in sc.values())
    json.dumps(sc)
