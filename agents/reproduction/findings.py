"""The findings of ``lorentz-gym reproduce``: where the printed paper and the reproduction disagree.

:func:`findings` turns a report dict of :func:`agents.reproduction.report.reproduce` into the
numbered prose of ``report.md`` (also stored under ``"findings"`` in ``report.json``): the eq. (30)
sign error, what the simulation shows at the derived and at the printed theta1, the saddle that
is reached but not held, eq. (25)'s vanishing coefficient, the degenerate alpha = +-2 rows of
Table 1, and alpha <-> q/m. Every number in the text is read from the report.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["findings"]


def findings(r: dict[str, Any]) -> list[str]:
    """The numbered findings (one string each) for a report dict ``r`` without its ``"findings"`` key."""
    s = r["section54"]
    m, mp = r["manoeuvre"], r["manoeuvre_paper_theta1"]
    lin1 = r["linearization"]["1"]
    ta = next(x for x in lin1 if x["theta"] not in (0.0, math.pi))
    return [
        "Eq. (30) as printed, theta1 = arccos(1 - (J3 + J-1)/(4R)), does not follow from eq. (29): "
        "J3 - 3R(1 - cos theta1) = J-1 + R(1 - cos theta1) gives cos theta1 = 1 - (J3 - J-1)/(4R) = "
        f"{s['cos_theta1']:.4f}, i.e. theta1 = {s['theta1']:.4f} rad = {s['theta1_over_pi']:.4f} pi on the branch "
        f"between the start pi and the target 5pi/3 (independent bisection on the two curves: "
        f"{s['theta1_numeric']:.10f} rad). The printed formula gives cos = {s['cos_theta1_paper']:.4f}, "
        f"theta1 = {s['theta1_paper']:.4f} rad = {s['theta1_paper_over_pi']:.4f} pi (principal arccos "
        f"{s['theta1_paper_principal']:.4f} rad, off the path), which is the printed 'theta1 ~ 5pi/4': the paper's "
        "number follows its sign error, so this is not an extraction artefact.",
        f"Simulation supports the derived value: switching at it (DOP853, event-located at theta = theta1, reached "
        f"at t = {m['switch_time_s']:.4f} s; quadrature of the energy integral gives "
        f"{r['switch_time_quadrature_s']:.4f} s) brings the state to d = {m['closest_approach']:.2e} "
        f"of (5pi/3, 0) at t = "
        f"{m['closest_approach_time_s']:.0f} s. Switching at the printed theta1 (t = {mp['switch_time_s']:.1f} s, "
        f"{s['theta1'] - s['theta1_paper']:.3f} rad before the real crossing) gives a closest approach of only "
        f"d = {mp['closest_approach']:.3f} (at t = {mp['closest_approach_time_s']:.0f} s): there the alpha = -1 "
        f"energy is J3 - (J3 + J-1) = -J-1, {mp['energy_after_switch_minus_J_minus1_over_R']:+.3f} R off the "
        "target's level, a libration inside the pi well that never reaches 5pi/3.",
        f"The target is not held: (5pi/3, 0) is a saddle of alpha = -1 (eigenvalues +-{s['saddle_rate']:.3e} s^-1), "
        "the only alpha for which it is an equilibrium at all (alpha* = -2 cos(5pi/3) = -1). The state approaches it "
        "along the stable manifold (d -> 0 only as t -> infinity) and leaves along the unstable one: "
        f"d < 0.05 for {m['stay_below']['0.05']:.0f} s and d < 0.01 for {m['stay_below']['0.01']:.0f} s around the "
        f"closest approach, then it leaves {m['exit'].get('side', '(still held at the end)')} at "
        f"t = {m['exit'].get('time_s', float('nan')):.0f} s. Its alpha = -1 energy after the switch is "
        f"{m['energy_after_switch_minus_J_minus1_over_R']:+.1e} R from the separatrix level (integration and event "
        "round-off), which decides the side: just below it, the orbit is a long libration in the pi well that "
        f"passes near both saddles and comes back near the target ({m['returns_below']} later visit(s) with d < 0.05 "
        f"within {m['t_end_s']:.0f} s, the first at t = {m['first_return_s'] or float('nan'):.0f} s); just above, it "
        "would rotate. How long it lingers is set by the integration precision (precision sweep): "
        "holding the target needs feedback (further switching).",
        "Eq. (25) as printed, d2theta/dt2 + R (sin 2theta_a + alpha sin theta_a) theta = 0, has as coefficient the "
        "equilibrium condition (21), identically zero at theta_a (here "
        f"{ta['k_eq25_printed']:.1e} s^-2 at alpha = 1). Linearizing V'(theta) gives "
        "R (2 cos 2theta_a + alpha cos theta_a) = R (alpha^2/2 - 2) "
        f"({ta['k']:.4e} s^-2 at alpha = 1), negative for |alpha| < 2: theta_a is always a saddle, as Table 1 says. "
        "Eqs. (23) R(2 + alpha) and (24) R(2 - alpha) are correct.",
        "Table 1 is titled 'stability of the linearized equations', but at alpha = 2 (theta = pi) and alpha = -2 "
        "(theta = 0) the linearization has a double zero eigenvalue and decides nothing; there V'' = 0 and "
        "V'''' = -6R < 0 (a degenerate maximum), so those points are unstable: the paper's entries are right, by the "
        "nonlinear argument. All seven rows agree with the computed classification"
        + ("." if r["table1_all_agree"] else " EXCEPT where marked below."),
        f"alpha <-> q/m (eq. 19, |B0| = {abs(r['params']['B0']):.1e} Wb m): alpha = 1 needs |q/m| = "
        f"{r['q_over_m_alpha1']:.3e} C/kg (paper: 3.15e-5), alpha = 3 needs {r['q_over_m_alpha3']:.3e} C/kg, i.e. "
        f"{r['charge_per_end_mass_alpha1_C'] * 1e3:.3f} mC and {r['charge_per_end_mass_alpha3_C'] * 1e3:.3f} mC on "
        f"each {r['params']['mass'] / 2:g} kg end mass (m in eq. 18 is one end mass, I_y = 2 m a^2). "
        "With the paper's B0 < 0, eq. (19)'s signed q/m of a positive alpha is negative: that is the charge "
        "of end B; end A, the end the pitch angle points at, carries the positive charge (derived in "
        "SatelliteParams and checked with the rigid-dumbbell truth model; the paper quotes the magnitude).",
    ]
