"""The mathematics of Yamakawa, Hachiyama & Bando (2012), sections 5.2-5.4, from the physics core.

Pure functions returning data, numpy and :mod:`math` only (no scipy, no matplotlib), on top of
:mod:`lorentz_gym.physics` (``potential``, ``energy``, ``angular_acceleration``,
``SatelliteParams``); nothing re-types eq. (20):

* :func:`equilibria`: every equilibrium of eq. (20) and its Lyapunov stability, for any real
  ``alpha``; :func:`potential_derivative` (the derivatives of V that decide it) and
  :func:`linear_coefficients` (the linearization, eqs. 23-25);
* :func:`table1` and :func:`compare_table1`: Table 1 regenerated and compared with the paper's,
  transcribed in :data:`PAPER_TABLE1`; :func:`stability` (the equilibria per alpha as data);
* :func:`section54`: R, J3, J-1 and the crossing angle theta1 of eqs. (27)-(30), derived and as
  printed (the eq. 30 erratum); :func:`charge_table` (alpha <-> q/m, eq. 19) and
  :func:`compare_printed_values` (the printed numbers of :data:`PAPER_VALUES` checked at their
  printed precision).

The scipy simulation of the manoeuvre, the figures and the report written by
``lorentz-gym reproduce`` live in :mod:`agents.reproduction`.

Units: theta in rad, theta_dot in rad/s, R and J in s^-2, q/m in C/kg, charge in C.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from lorentz_gym.physics import (
    SCALAR,
    TWO_PI,
    SatelliteParams,
    angular_acceleration,
    energy,
    potential,
)
from lorentz_gym.validate import finite_real, integer_in_range

__all__ = [
    "MANOEUVRE_ALPHA_AFTER",
    "MANOEUVRE_ALPHA_BEFORE",
    "MANOEUVRE_START",
    "MANOEUVRE_TARGET",
    "PAPER_TABLE1",
    "PAPER_VALUES",
    "STABLE",
    "TABLE1_ALPHAS",
    "UNSTABLE",
    "charge_table",
    "compare_printed_values",
    "compare_table1",
    "equilibria",
    "linear_coefficients",
    "potential_derivative",
    "resolve_params",
    "section54",
    "stability",
    "table1",
]

STABLE = "stable"
UNSTABLE = "unstable"

#: The seven representative charge ratios of Table 1 / Figs. 6-12, cases (i)-(vii).
TABLE1_ALPHAS: tuple[float, ...] = (3.0, 2.0, 1.0, 0.0, -1.0, -2.0, -3.0)

#: Table 1 of the paper ("The stability properties of the linearized equations"),
#: Yamakawa, Hachiyama & Bando, Acta Astronautica 70 (2012) 77-84, p. 81,
#: transcribed cell by cell. Columns: theta = 2 n pi, theta = (2n+1) pi, theta = theta_a
#: (cos theta_a = -alpha/2); "-" means the paper lists no such equilibrium.
#: Case (iv) (alpha = 0) prints in the theta_a column "theta_a = n pi: stable;
#: theta_a = n pi + pi/2: unstable"; the n pi part repeats the first two columns, so it is
#: kept as ``extra`` and checked against them, and the theta_a cell proper is "unstable".
PAPER_TABLE1: tuple[dict[str, Any], ...] = (
    {"case": "(i)", "condition": "2 < alpha", "alpha": 3.0, "2npi": STABLE, "(2n+1)pi": UNSTABLE, "theta_a": "-"},
    {"case": "(ii)", "condition": "alpha = 2", "alpha": 2.0, "2npi": STABLE, "(2n+1)pi": UNSTABLE, "theta_a": "-"},
    {
        "case": "(iii)",
        "condition": "0 < alpha < 2",
        "alpha": 1.0,
        "2npi": STABLE,
        "(2n+1)pi": STABLE,
        "theta_a": UNSTABLE,
    },
    {
        "case": "(iv)",
        "condition": "alpha = 0",
        "alpha": 0.0,
        "2npi": STABLE,
        "(2n+1)pi": STABLE,
        "theta_a": UNSTABLE,
        "extra": {"npi": STABLE},
    },
    {
        "case": "(v)",
        "condition": "-2 < alpha < 0",
        "alpha": -1.0,
        "2npi": STABLE,
        "(2n+1)pi": STABLE,
        "theta_a": UNSTABLE,
    },
    {"case": "(vi)", "condition": "alpha = -2", "alpha": -2.0, "2npi": UNSTABLE, "(2n+1)pi": STABLE, "theta_a": "-"},
    {"case": "(vii)", "condition": "alpha < -2", "alpha": -3.0, "2npi": UNSTABLE, "(2n+1)pi": STABLE, "theta_a": "-"},
)

#: Numbers printed in the paper (sections 5.3 and 5.4), with the precision they are printed at.
PAPER_VALUES: dict[str, dict[str, Any]] = {
    "R": {"value": 1.82e-6, "unit": "s^-2", "printed": "R = 1.82e-6 s^-2", "sig": 3},
    "J3": {"value": 1.20e-5, "unit": "s^-2", "printed": "J3 = 1.20e-5 s^-2", "sig": 3},
    "J_minus1": {"value": 4.55e-7, "unit": "s^-2", "printed": "J-1 = 4.55e-7 s^-2", "sig": 3},
    "q_over_m_alpha1": {"value": 3.15e-5, "unit": "C/kg", "printed": "q = 3.15e-5 C/kg (alpha = 1)", "sig": 3},
    "theta1": {"value": 1.25 * math.pi, "unit": "rad", "printed": "theta1 ~ 5 pi / 4", "sig": None},
}

#: Section 5.4: start on curve 1 at (theta, theta_dot) = (pi, 0.0015 rad/s) with alpha = 3,
#: target (5 pi / 3, 0) on curve 2 of alpha = -1.
MANOEUVRE_START: tuple[float, float] = (math.pi, 0.0015)
MANOEUVRE_TARGET: float = 5.0 * math.pi / 3.0
MANOEUVRE_ALPHA_BEFORE: float = 3.0
MANOEUVRE_ALPHA_AFTER: float = -1.0


def resolve_params(params: SatelliteParams | None) -> SatelliteParams:
    """``params``, or the paper's :class:`SatelliteParams` when None; ``ValueError`` for anything else."""
    if params is None:
        return SatelliteParams()
    if not isinstance(params, SatelliteParams):
        raise ValueError(f"params must be a SatelliteParams or None, got {type(params).__name__}")
    return params


# -- equilibria and stability (section 5.2, Table 1) --------------------------
def potential_derivative(theta: Any, alpha: Any, R: float, order: int, xp: Any = np) -> Any:
    """The ``order``-th derivative d^k V / d theta^k of the potential V of eq. (26), s^-2 (per rad^k).

    V(theta) = R/2 (1 - cos 2 theta) + alpha R (1 - cos theta) is
    :func:`lorentz_gym.physics.potential`; order 0 returns it, order 1 is
    -theta'' (:func:`lorentz_gym.physics.angular_acceleration`), and for k >= 1
    V^(k) = -R [2^(k-1) cos(2 theta + k pi/2) + alpha cos(theta + k pi/2)].
    """
    order = integer_in_range("order", order, 0)
    if order == 0:
        return potential(theta, alpha, R, xp)
    if order == 1:
        return -angular_acceleration(theta, alpha, R, xp)
    shift = order * math.pi / 2.0
    return -R * (2.0 ** (order - 1) * xp.cos(2.0 * theta + shift) + alpha * xp.cos(theta + shift))


def _derivatives_at_npi(parity: int, alpha: float, R: float, kmax: int = 8) -> list[float]:
    """V^(k)(n pi) for k = 2..kmax, exactly: -R cos(k pi/2) [2^(k-1) + (-1)^n alpha].

    cos(2 n pi + k pi/2) = cos(k pi/2) and cos(n pi + k pi/2) = (-1)^n cos(k pi/2) are
    integers, so the sign of each coefficient is exact in floating point (no cos(pi) rounding).
    """
    sign_n = -1.0 if parity else 1.0
    out = []
    for k in range(2, kmax + 1):
        c = (1.0, 0.0, -1.0, 0.0)[k % 4]
        out.append(-R * c * (2.0 ** (k - 1) + sign_n * alpha))
    return out


def _kind_from_taylor(derivs: Sequence[float]) -> str:
    """Lyapunov stability of an equilibrium of theta'' = -V'(theta) from V^(2), V^(3), ...

    The first non-vanishing derivative decides: even order and positive -> strict local
    minimum of V -> a centre, Lyapunov-stable; even order and negative (a maximum) or odd
    order (an inflection) -> unstable.
    """
    for k, d in enumerate(derivs, start=2):
        if d != 0.0:
            return STABLE if (k % 2 == 0 and d > 0.0) else UNSTABLE
    raise ValueError("all potential derivatives vanish: the potential is flat, stability undecided")  # unreachable


def equilibria(alpha: float, params: SatelliteParams | None = None) -> list[tuple[float, str]]:
    """Every equilibrium of eq. (20) in [0, 2 pi) and its Lyapunov stability, for any real ``alpha``.

    Equilibria satisfy sin theta (2 cos theta + alpha) = 0 (eq. 22): theta = 0, pi, and
    theta_a = +-arccos(-alpha/2) where |alpha| < 2 (at |alpha| = 2, theta_a merges with pi
    or 0 and is not listed twice).

    The system is conservative, so an equilibrium is "stable" (a centre, Lyapunov-stable)
    iff it is a strict local minimum of the potential V(theta) = R sin^2 theta +
    alpha R (1 - cos theta), and "unstable" otherwise. This is decided by the first
    non-vanishing derivative of V, not by the linearization alone: where the linearization
    has a zero eigenvalue (alpha = 2 at theta = pi, alpha = -2 at theta = 0), V''(theta) = 0
    and V''''(theta) = -6 R < 0, so the point is a degenerate maximum: unstable. At
    theta_a, V'' = R (2 cos 2 theta_a + alpha cos theta_a) = -2 R (1 - c)(1 + c) with
    c = -alpha/2, which is < 0 for every |alpha| < 2: always a saddle.

    Args:
        alpha: charge ratio of eq. (19), dimensionless, any finite real number.
        params: satellite parameters (default: the paper's). R only scales time, so the
            result does not depend on it; it is accepted for a uniform interface.

    Returns:
        ``[(theta, kind), ...]`` sorted by theta (rad, in [0, 2 pi)), kind "stable" or "unstable".

    Raises:
        ValueError: ``alpha`` is not a finite real number, or ``params`` is not a SatelliteParams.
    """
    a = finite_real("alpha", alpha)
    R = resolve_params(params).R
    out: list[tuple[float, str]] = [
        (0.0, _kind_from_taylor(_derivatives_at_npi(0, a, R))),
        (math.pi, _kind_from_taylor(_derivatives_at_npi(1, a, R))),
    ]
    if abs(a) < 2.0:
        c = -0.5 * a  # exact; |c| < 1, so theta_a is distinct from 0 and pi
        v2 = -2.0 * R * (1.0 - c) * (1.0 + c)  # = V''(theta_a) = R (alpha^2/2 - 2) < 0
        kind = _kind_from_taylor([v2])
        ta = math.acos(c)
        out += [(ta, kind), (TWO_PI - ta, kind)]
    return sorted(out)


def _classify_columns(alpha: float, params: SatelliteParams | None = None) -> dict[str, str]:
    """Table 1's three columns for one alpha from :func:`equilibria`."""
    cols = {"2npi": "-", "(2n+1)pi": "-", "theta_a": "-"}
    others: set[str] = set()
    for theta, kind in equilibria(alpha, params):
        if theta == 0.0:
            cols["2npi"] = kind
        elif theta == math.pi:
            cols["(2n+1)pi"] = kind
        else:
            others.add(kind)
    if others:
        cols["theta_a"] = "/".join(sorted(others))
    return cols


def table1(alphas: Iterable[float] = TABLE1_ALPHAS, params: SatelliteParams | None = None) -> list[dict[str, Any]]:
    """Table 1 regenerated: per alpha, the kind at theta = 2 n pi, (2n+1) pi and theta_a ("-": none)."""
    rows = []
    for a in alphas:
        a = finite_real("alpha", a)
        row: dict[str, Any] = {"alpha": a}
        row.update(_classify_columns(a, params))
        row["theta_a_over_pi"] = [t / math.pi for t, _ in equilibria(a, params) if t not in (0.0, math.pi)]
        rows.append(row)
    return rows


def compare_table1(params: SatelliteParams | None = None) -> list[dict[str, Any]]:
    """Row-by-row comparison of :func:`table1` with :data:`PAPER_TABLE1`.

    Each row holds the paper's cells, the computed cells, a per-column ``match`` dict and
    ``agree`` (all columns, plus the ``extra`` claims of case (iv), agree).
    """
    out = []
    for paper in PAPER_TABLE1:
        computed = table1([paper["alpha"]], params)[0]
        match = {col: paper[col] == computed[col] for col in ("2npi", "(2n+1)pi", "theta_a")}
        for where, kind in paper.get("extra", {}).items():
            if where == "npi":  # "theta = n pi: stable" <=> both the 2n pi and (2n+1) pi columns
                match["extra:npi"] = computed["2npi"] == kind and computed["(2n+1)pi"] == kind
        out.append(
            {
                "case": paper["case"],
                "condition": paper["condition"],
                "alpha": paper["alpha"],
                "paper": {k: paper[k] for k in ("2npi", "(2n+1)pi", "theta_a")} | dict(paper.get("extra", {})),
                "computed": {k: computed[k] for k in ("2npi", "(2n+1)pi", "theta_a")},
                "theta_a_over_pi": computed["theta_a_over_pi"],
                "match": match,
                "agree": all(match.values()),
            }
        )
    return out


def linear_coefficients(alpha: float, params: SatelliteParams | None = None) -> list[dict[str, Any]]:
    """Linearization d2(dtheta)/dt2 + k dtheta = 0 at each equilibrium: k = V''(theta_e), s^-2.

    Also returns the coefficient as printed in the paper's eq. (25) at theta_a,
    R (sin 2 theta_a + alpha sin theta_a), which is the equilibrium condition (21) and
    vanishes identically, next to the correct R (2 cos 2 theta_a + alpha cos theta_a)
    = R (alpha^2 / 2 - 2); eqs. (23) and (24) (R (2 + alpha), R (2 - alpha)) are right.
    """
    a = finite_real("alpha", alpha)
    R = resolve_params(params).R
    rows = []
    for theta, kind in equilibria(a, params):
        k = float(potential_derivative(theta, a, R, 2, SCALAR))
        row = {"theta": theta, "kind": kind, "k": k, "eigenvalues": _eig_text(k)}
        if theta not in (0.0, math.pi):
            row["k_eq25_printed"] = R * (math.sin(2 * theta) + a * math.sin(theta))
            row["k_closed_form"] = R * (0.5 * a * a - 2.0)
        rows.append(row)
    return rows


def _eig_text(k: float) -> str:
    if k > 0:
        return f"+-{math.sqrt(k):.3e} i (centre)"
    if k < 0:
        return f"+-{math.sqrt(-k):.3e} (saddle)"
    return "0, 0 (degenerate)"


# -- section 5.4 ----------------------------------------------------------------
def _crossing_cos(J_a: float, alpha_a: float, J_b: float, alpha_b: float, R: float) -> float:
    """cos theta where the level sets J_a (alpha_a) and J_b (alpha_b) cross.

    Equal theta and theta_dot on both: J_a - alpha_a R (1 - cos) = J_b - alpha_b R (1 - cos)
    (the sin^2 terms cancel), so 1 - cos theta = (J_a - J_b) / ((alpha_a - alpha_b) R).
    """
    return 1.0 - (J_a - J_b) / ((alpha_a - alpha_b) * R)


def _branch(cos_value: float, lo: float, hi: float) -> float:
    """The solution of cos theta = cos_value (|cos_value| <= 1) in [lo, hi] (rad), lo in [0, 2 pi)."""
    base = math.acos(cos_value)
    for cand in (base, TWO_PI - base, base + TWO_PI, TWO_PI - base + TWO_PI):
        if lo - 1e-12 <= cand <= hi + 1e-12:
            return cand
    raise ValueError(f"no solution of cos theta = {cos_value} in [{lo}, {hi}]")


def _bisect(f: Callable[[float], float], lo: float, hi: float, iters: int = 200) -> float:
    flo = f(lo)
    if flo * f(hi) > 0.0:
        raise ValueError("bisection bracket does not contain a sign change")
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if fm == 0.0 or hi - lo < 4e-16 * max(1.0, abs(mid)):
            return mid
        if (fm > 0.0) == (flo > 0.0):
            lo, flo = mid, fm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def section54(params: SatelliteParams | None = None) -> dict[str, Any]:
    """R, J3, J-1 and the crossing angle theta1 of section 5.4 (eqs. 27-30), derived and as printed.

    * J3 = J(pi, 0.0015 rad/s; alpha = 3) (curve 1), J-1 = J(5 pi/3, 0; alpha = -1) (curve 2),
      both from :func:`lorentz_gym.physics.energy`.
    * Eq. (29), J3 - 3 R (1 - cos theta1) = J-1 + R (1 - cos theta1), gives
      cos theta1 = 1 - (J3 - J-1) / (4 R) (``theta1``), taken on the branch the state crosses,
      between the start pi and the target 5 pi/3. ``theta1_numeric`` solves the same crossing
      independently by bisection on the two curves' theta_dot^2 (from the core's potential).
    * The printed eq. (30) reads theta1 = arccos(1 - (J3 + J-1) / (4 R)); ``theta1_paper`` is
      that formula on the same branch (its principal value ``theta1_paper_principal`` lies in
      (0, pi), off the path), which reproduces the printed "theta1 ~ 5 pi/4".

    All angles in rad, J and R in s^-2, rates in rad/s.
    """
    p = resolve_params(params)
    R = p.R
    th0, w0 = MANOEUVRE_START
    a3, am1 = MANOEUVRE_ALPHA_BEFORE, MANOEUVRE_ALPHA_AFTER
    target = MANOEUVRE_TARGET
    J3 = float(energy(th0, w0, a3, R, SCALAR))
    Jm1 = float(energy(target, 0.0, am1, R, SCALAR))
    cos1 = _crossing_cos(J3, a3, Jm1, am1, R)
    theta1 = _branch(cos1, th0, target)
    cos_paper = 1.0 - (J3 + Jm1) / (4.0 * R)
    theta1_paper = _branch(cos_paper, th0, target)

    def gap(th: float) -> float:  # theta_dot^2/2 on curve 1 minus on curve 2
        return (J3 - float(potential(th, a3, R, SCALAR))) - (Jm1 - float(potential(th, am1, R, SCALAR)))

    theta1_numeric = _bisect(gap, th0, target)
    rate1 = math.sqrt(2.0 * (J3 - float(potential(theta1, a3, R, SCALAR))))
    rate1_c2 = math.sqrt(2.0 * (Jm1 - float(potential(theta1, am1, R, SCALAR))))
    rate_paper_c1 = math.sqrt(2.0 * (J3 - float(potential(theta1_paper, a3, R, SCALAR))))
    return {
        "R": R,
        "omega0": p.omega0,
        "J3": J3,
        "J_minus1": Jm1,
        "cos_theta1": cos1,
        "theta1": theta1,
        "theta1_over_pi": theta1 / math.pi,
        "theta1_numeric": theta1_numeric,
        "rate_at_theta1": rate1,
        "rate_at_theta1_curve2": rate1_c2,
        "eq29_residual": (J3 - 3 * R * (1 - math.cos(theta1))) - (Jm1 + R * (1 - math.cos(theta1))),
        "cos_theta1_paper": cos_paper,
        "theta1_paper": theta1_paper,
        "theta1_paper_over_pi": theta1_paper / math.pi,
        "theta1_paper_principal": math.acos(cos_paper),
        "rate_at_theta1_paper_curve1": rate_paper_c1,
        "curve2_gap_at_theta1_paper": gap(theta1_paper),
        "saddle_rate": math.sqrt(-float(potential_derivative(target, am1, R, 2, SCALAR))),
    }


# -- alpha <-> q/m --------------------------------------------------------------
def charge_table(alphas: Iterable[float] = (1.0, 3.0), params: SatelliteParams | None = None) -> list[dict[str, float]]:
    """Specific charge (C/kg, signed and magnitude) and charge per end mass (C) for each alpha (eq. 19)."""
    p = resolve_params(params)
    rows = []
    for a in alphas:
        a = finite_real("alpha", a)
        qm = float(p.alpha_to_q_over_m(a))
        q = float(p.alpha_to_charge(a))
        rows.append(
            {"alpha": a, "q_over_m": qm, "abs_q_over_m": abs(qm), "charge_per_end_mass_C": q, "abs_charge_C": abs(q)}
        )
    return rows


# -- the printed numbers and the stability data ---------------------------------
def _agrees_at_printed_precision(value: float, paper: float, sig: int) -> bool:
    return f"{value:.{sig - 1}e}" == f"{paper:.{sig - 1}e}"


def compare_printed_values(params: SatelliteParams | None = None) -> list[dict[str, Any]]:
    """R, J3, J-1 (s^-2) and |q/m| at alpha = 1 (C/kg) reproduced and compared with :data:`PAPER_VALUES`.

    One row per quantity: the paper's value and printed text, the reproduced value, the unit, the
    relative difference and whether both agree at the precision the paper prints.
    """
    p = resolve_params(params)
    s54 = section54(p)
    values = {
        "R": s54["R"],
        "J3": s54["J3"],
        "J_minus1": s54["J_minus1"],
        "q_over_m_alpha1": charge_table((1.0,), p)[0]["abs_q_over_m"],
    }
    checks = []
    for key, val in values.items():
        pv = PAPER_VALUES[key]
        checks.append(
            {
                "quantity": key,
                "paper": pv["value"],
                "printed": pv["printed"],
                "reproduced": val,
                "unit": pv["unit"],
                "relative_difference": (val - pv["value"]) / pv["value"],
                "agrees_at_printed_precision": _agrees_at_printed_precision(val, pv["value"], pv["sig"]),
            }
        )
    return checks


def stability(
    alphas: Iterable[float] = TABLE1_ALPHAS, params: SatelliteParams | None = None
) -> dict[str, list[dict[str, Any]]]:
    """The :func:`equilibria` of each alpha as data, keyed by ``f"{alpha:g}"``: theta (rad), theta/pi, kind."""
    p = resolve_params(params)
    values = [finite_real("alpha", a) for a in alphas]
    return {
        f"{a:g}": [{"theta": t, "theta_over_pi": t / math.pi, "kind": k} for t, k in equilibria(a, p)] for a in values
    }
