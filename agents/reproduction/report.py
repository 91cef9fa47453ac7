"""``report.json`` and ``report.md`` of ``lorentz-gym reproduce``: sections 5.2-5.4 regenerated.

:func:`reproduce` computes every number from :mod:`lorentz_gym.paper` (Table 1, the linearization,
the section 5.4 numbers and the printed values compared) and :mod:`agents.reproduction.simulation`
(the manoeuvre, a precision sweep, quadrature times), draws Figs. 6-13 with
:mod:`agents.reproduction.figures`, and writes ``report.json`` (the report dict, with the
:mod:`agents.reproduction.findings`) and ``report.md`` (:mod:`agents.reproduction.markdown`).

Units: theta in rad, theta_dot in rad/s, t in s, R and J in s^-2, q/m in C/kg, charge in C.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from agents.reproduction.figures import (
    FIG_NUMBERS,
    MANOEUVRE_FIGURE,
    phase_portrait_filename,
    plot_manoeuvre,
    plot_phase_portrait,
)
from agents.reproduction.findings import findings
from agents.reproduction.markdown import render_report_md
from agents.reproduction.simulation import arc_time, simulate_manoeuvre
from lorentz_gym.paper import (
    MANOEUVRE_ALPHA_BEFORE,
    MANOEUVRE_START,
    TABLE1_ALPHAS,
    charge_table,
    compare_printed_values,
    compare_table1,
    linear_coefficients,
    resolve_params,
    section54,
    stability,
)
from lorentz_gym.physics import SatelliteParams

__all__ = ["PAPER_REFERENCE", "PRECISION_SWEEP", "reproduce"]

PAPER_REFERENCE = (
    "H. Yamakawa, S. Hachiyama, M. Bando, Attitude dynamics of a pendulum-shaped charged satellite, "
    "Acta Astronautica 70 (2012) 77-84"
)
#: (rtol, atol) of the DOP853 runs of the precision sweep: the time spent near the saddle vs. tolerance.
PRECISION_SWEEP: tuple[tuple[float, float], ...] = ((1e-8, 1e-11), (1e-10, 1e-13), (1e-12, 1e-15))


def _scalars(sim: dict[str, Any]) -> dict[str, Any]:
    """A :func:`simulate_manoeuvre` result without its sampled trajectories (the JSON part)."""
    return {k: v for k, v in sim.items() if not isinstance(v, np.ndarray)}


def _precision_sweep(params: SatelliteParams) -> list[dict[str, Any]]:
    sweep = []
    for rtol, atol in PRECISION_SWEEP:
        r = simulate_manoeuvre(params=params, rtol=rtol, atol=atol, n_samples=10)
        sweep.append(
            {
                "rtol": rtol,
                "atol": atol,
                "closest_approach": r["closest_approach"],
                "closest_approach_after_switch_s": r["closest_approach_after_switch_s"],
                "energy_after_switch_minus_J_minus1_over_R": r["energy_after_switch_minus_J_minus1_over_R"],
                "stay_below_0.05_s": r["stay_below"]["0.05"],
                "stay_below_0.01_s": r["stay_below"]["0.01"],
                "exit_side": r["exit"].get("side", "held"),
            }
        )
    return sweep


def reproduce(
    out_dir: str | Path,
    params: SatelliteParams | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Regenerate sections 5.2-5.4: Figs. 6-13 as PNGs, ``report.json`` and ``report.md`` in ``out_dir``.

    Returns the report dict (the content of ``report.json``). ``progress`` (e.g. ``print``)
    gets one line per figure.
    """
    p = resolve_params(params)
    say = progress or (lambda _msg: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s54 = section54(p)
    sim = simulate_manoeuvre(params=p)
    sim_paper = simulate_manoeuvre(theta_switch=s54["theta1_paper"], params=p)
    t_quad = arc_time(MANOEUVRE_START[0], s54["theta1"], s54["J3"], MANOEUVRE_ALPHA_BEFORE, p)
    t_quad_paper = arc_time(MANOEUVRE_START[0], s54["theta1_paper"], s54["J3"], MANOEUVRE_ALPHA_BEFORE, p)
    sweep = _precision_sweep(p)
    charges = charge_table((1.0, 3.0), p)
    figures = []
    for a in TABLE1_ALPHAS:
        name = phase_portrait_filename(a)
        plot_phase_portrait(a, out / name, p)
        figures.append(name)
        say(f"  Fig. {FIG_NUMBERS[a]:>2} (alpha = {a:+g}) -> {out / name}")
    plot_manoeuvre(out / MANOEUVRE_FIGURE, sim, sim_paper, p)
    figures.append(MANOEUVRE_FIGURE)
    say(f"  Fig. 13 (manoeuvre)    -> {out / MANOEUVRE_FIGURE}")

    cmp1 = compare_table1(p)
    report: dict[str, Any] = {
        "paper": PAPER_REFERENCE,
        "params": asdict(p),
        "R": s54["R"],
        "omega0": s54["omega0"],
        "q_over_m_alpha1": charges[0]["abs_q_over_m"],
        "q_over_m_alpha1_signed": charges[0]["q_over_m"],
        "q_over_m_alpha3": charges[1]["abs_q_over_m"],
        "charge_per_end_mass_alpha1_C": charges[0]["abs_charge_C"],
        "charge_per_end_mass_alpha3_C": charges[1]["abs_charge_C"],
        "charges": charges,
        "J3": s54["J3"],
        "J_minus1": s54["J_minus1"],
        "theta1": s54["theta1"],
        "theta1_paper": s54["theta1_paper"],
        "section54": s54,
        "switch_time_s": sim["switch_time_s"],
        "switch_time_quadrature_s": t_quad,
        "switch_time_paper_theta1_quadrature_s": t_quad_paper,
        "closest_approach": sim["closest_approach"],
        "closest_approach_time_s": sim["closest_approach_time_s"],
        "manoeuvre": _scalars(sim),
        "manoeuvre_paper_theta1": _scalars(sim_paper),
        "precision_sweep": sweep,
        "checks": compare_printed_values(p),
        "table1": cmp1,
        "table1_all_agree": all(r["agree"] for r in cmp1),
        "linearization": {f"{a:g}": linear_coefficients(a, p) for a in (1.0, 0.0, -1.0)},
        "stability": stability(TABLE1_ALPHAS, p),
        "figures": figures,
    }
    report["findings"] = findings(report)
    (out / "report.json").write_text(json.dumps(report, indent=2, sort_keys=False) + "\n")
    (out / "report.md").write_text(render_report_md(report))
    return report
