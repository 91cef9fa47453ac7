"""Reproduction of Yamakawa, Hachiyama & Bando (2012), sections 5.2-5.4, from the physics core.

Everything here reads the dynamics from :mod:`lorentz_gym.physics` (``potential``,
``energy``, ``angular_acceleration``, ``rhs``, ``distance``, ``SatelliteParams``);
nothing re-types eq. (20). The module has three layers:

* pure functions returning data: :func:`equilibria` (every equilibrium of
  eq. 20 and its Lyapunov stability for any real ``alpha``), :func:`table1`
  and :func:`compare_table1` (Table 1 regenerated and compared with the
  paper's, transcribed in :data:`PAPER_TABLE1`), :func:`section54` (R, J3,
  J-1 and the crossing angle theta1 of eqs. 27-30), :func:`simulate_manoeuvre`
  (the alpha = 3 -> -1 switching manoeuvre integrated with scipy's DOP853 and
  an event at the exact crossing) and :func:`charge_table` (alpha <-> q/m);
* plotting functions (:func:`plot_phase_portrait`, :func:`plot_manoeuvre`);
* :func:`reproduce`, which writes the figures, ``report.json`` and
  ``report.md`` (used by ``lorentz-gym reproduce``).

scipy and matplotlib are imported inside the functions that need them, so
``import lorentz_gym.analysis`` stays as light as ``import lorentz_gym``.

Units: theta in rad, theta_dot in rad/s, t in s, R and J in s^-2, q/m in C/kg,
charge in C; the distance d of :func:`lorentz_gym.physics.distance` is
dimensionless (angle error in rad, rate in units of omega0 = sqrt(R)).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from lorentz_gym.physics import (
    SCALAR,
    TWO_PI,
    SatelliteParams,
    angular_acceleration,
    distance,
    energy,
    potential,
    rhs,
    wrap_angle,
)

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
    "compare_table1",
    "equilibria",
    "arc_time",
    "plot_manoeuvre",
    "plot_phase_portrait",
    "potential_derivative",
    "render_report_md",
    "reproduce",
    "section54",
    "simulate_manoeuvre",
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

_FIG_NUMBERS = {3.0: 6, 2.0: 7, 1.0: 8, 0.0: 9, -1.0: 10, -2.0: 11, -3.0: 12}


# -- input checks -------------------------------------------------------------
def _check_alpha(alpha: Any, name: str = "alpha") -> float:
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a finite real number (any value in (-inf, inf)), got {alpha!r}")
    value = float(alpha)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite real number (any value in (-inf, inf)), got {alpha!r}")
    return value


def _params(params: SatelliteParams | None) -> SatelliteParams:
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
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ValueError(f"order must be an integer >= 0, got {order!r}")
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
    a = _check_alpha(alpha)
    R = _params(params).R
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
        a = _check_alpha(a)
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
    a = _check_alpha(alpha)
    R = _params(params).R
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
    p = _params(params)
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


def arc_time(
    theta_from: float, theta_to: float, J: float, alpha: float, params: SatelliteParams | None = None
) -> float:
    """Time (s) to go from ``theta_from`` to ``theta_to`` (rad) on the level set J (s^-2) at constant alpha.

    Quadrature of the energy integral, t = int d theta / sqrt(2 (J - V(theta))) with V the core's
    :func:`lorentz_gym.physics.potential`: an integration-free check of simulated times. The
    rate must not vanish on the open interval (no turning point inside).
    """
    from scipy.integrate import quad

    R = _params(params).R
    a = _check_alpha(alpha)

    def inv_rate(th: float) -> float:
        ke = J - float(potential(th, a, R, SCALAR))
        if ke <= 0.0:
            raise ValueError(f"the level set J = {J!r} has a turning point at theta = {th!r} rad inside the arc")
        return 1.0 / math.sqrt(2.0 * ke)

    t, _err = quad(inv_rate, theta_from, theta_to, epsabs=0.0, epsrel=1e-12, limit=200)
    return float(abs(t))


def simulate_manoeuvre(
    theta_switch: float | None = None,
    params: SatelliteParams | None = None,
    t_after: float = 60000.0,
    rtol: float = 1e-12,
    atol: float = 1e-15,
    thresholds: Sequence[float] = (0.05, 0.01),
    n_samples: int = 4000,
) -> dict[str, Any]:
    """Integrate the section 5.4 manoeuvre with scipy's DOP853 and exact, event-located switching.

    From (pi, 0.0015 rad/s) with alpha = 3 until theta first reaches ``theta_switch`` (rad,
    default: the derived crossing theta1 of :func:`section54`; an event of ``solve_ivp``
    stops there), then alpha = -1 for ``t_after`` seconds. The right-hand side is
    :func:`lorentz_gym.physics.rhs`. After the switch, local minima of the distance d to
    (5 pi/3, 0) (:func:`lorentz_gym.physics.distance`) are located by an event on
    d(d^2/2)/dt = 0, and each threshold crossing of d by an event on d - threshold.

    Returns a dict: ``switch_time_s``, ``switch_theta``, ``switch_theta_dot``,
    ``closest_approach`` (min d after the switch) and ``closest_approach_time_s``,
    ``stay_below`` {threshold: seconds of the continuous stay with d < threshold around the
    closest approach}, ``time_below`` (total over the run), ``spans_below`` (the [enter, leave]
    times), ``returns_below`` (later visits with d below the largest threshold) and
    ``first_return_s``, ``held`` (the stay around the closest approach lasts to the end), ``exit``
    (where and how the state leaves the target), ``energy_drift_after`` (max |J - J(switch)|/R),
    and sampled trajectories ``t``, ``theta``, ``theta_dot``, ``alpha`` for plotting.
    """
    from scipy.integrate import solve_ivp

    p = _params(params)
    R, w0 = p.R, p.omega0
    s54 = section54(p)
    th_sw = s54["theta1"] if theta_switch is None else float(theta_switch)
    th_start, rate_start = MANOEUVRE_START
    if not (th_start < th_sw < MANOEUVRE_TARGET):
        raise ValueError(f"theta_switch must be in (pi, 5 pi/3) rad, got {th_sw!r}")
    if not (t_after > 0.0 and math.isfinite(t_after)):
        raise ValueError(f"t_after must be a finite number of seconds > 0, got {t_after!r}")
    a1, a2 = MANOEUVRE_ALPHA_BEFORE, MANOEUVRE_ALPHA_AFTER
    target = MANOEUVRE_TARGET

    def f(alpha: float) -> Callable[[float, np.ndarray], list[float]]:
        def fun(_t: float, y: np.ndarray) -> list[float]:
            return list(rhs(y[0], y[1], alpha, R, SCALAR))

        return fun

    def hit_switch(_t: float, y: np.ndarray) -> float:
        return y[0] - th_sw

    hit_switch.terminal = True  # type: ignore[attr-defined]
    hit_switch.direction = 1.0  # type: ignore[attr-defined]
    sol1 = solve_ivp(
        f(a1), (0.0, 1e5), [th_start, rate_start], method="DOP853", rtol=rtol, atol=atol,
        events=hit_switch, dense_output=True,
    )  # fmt: skip
    if sol1.status != 1 or len(sol1.t_events[0]) == 0:
        raise RuntimeError("the alpha = 3 arc never reached theta_switch")
    t_sw = float(sol1.t_events[0][0])
    y_sw = sol1.y_events[0][0]

    def dist(y: Any) -> Any:
        return distance(y[0], y[1], target, w0, np)

    def d_rate(_t: float, y: np.ndarray) -> float:  # d/dt (d^2 / 2)
        e = wrap_angle(y[0] - target)
        return e * y[1] + y[1] * angular_acceleration(y[0], a2, R, SCALAR) / (w0 * w0)

    d_rate.direction = 1.0  # type: ignore[attr-defined]  # - -> + : a local minimum of d
    events: list[Any] = [d_rate]
    for thr in thresholds:

        def cross(_t: float, y: np.ndarray, thr: float = thr) -> float:
            return float(distance(y[0], y[1], target, w0, SCALAR)) - thr

        events.append(cross)
    sol2 = solve_ivp(
        f(a2), (t_sw, t_sw + t_after), [float(y_sw[0]), float(y_sw[1])], method="DOP853", rtol=rtol,
        atol=atol, events=events, dense_output=True,
    )  # fmt: skip
    # closest approach: the smallest local minimum found by the event (or an end point)
    cands_t = list(sol2.t_events[0]) + [sol2.t[0], sol2.t[-1]]
    cands_d = [float(dist(y)) for y in sol2.y_events[0]] + [float(dist(sol2.y[:, 0])), float(dist(sol2.y[:, -1]))]
    i_min = int(np.argmin(cands_d))
    d_min, t_min = cands_d[i_min], float(cands_t[i_min])

    spans_below: dict[str, list[tuple[float, float]]] = {}
    time_below: dict[str, float] = {}
    stay_below: dict[str, float] = {}
    for j, thr in enumerate(thresholds, start=1):
        inside = float(dist(sol2.y[:, 0])) < thr
        edges = ([float(sol2.t[0])] if inside else []) + [float(x) for x in sol2.t_events[j]]
        if len(edges) % 2 == 1:  # still inside at the end
            edges.append(float(sol2.t[-1]))
        spans = list(zip(edges[0::2], edges[1::2], strict=True))
        key = f"{thr:g}"
        spans_below[key] = spans
        time_below[key] = float(sum(b - a for a, b in spans))
        stay_below[key] = float(sum(b - a for a, b in spans if a <= t_min <= b))

    big = f"{max(thresholds):g}"
    around = [sp for sp in spans_below[big] if sp[0] <= t_min <= sp[1]]
    held = bool(around) and around[0][1] >= float(sol2.t[-1])
    d_end = float(dist(sol2.y[:, -1]))
    exit_info: dict[str, Any] = {"d_at_end": d_end}
    if around and not held:
        t_exit = around[0][1]
        y_exit = sol2.sol(t_exit)
        e_exit = float(wrap_angle(y_exit[0] - target))
        exit_info.update(
            {
                "time_s": t_exit,
                "theta": float(y_exit[0]),
                "theta_dot": float(y_exit[1]),
                "side": "over the saddle (theta > 5pi/3: rotation into the next well)"
                if e_exit > 0
                else "back below the saddle (theta < 5pi/3: falls back toward pi)",
            }
        )
    returns = [sp for sp in spans_below[big] if sp[0] > t_min]
    t_grid = np.linspace(t_sw, sol2.t[-1], n_samples)
    y_grid = sol2.sol(t_grid)
    j_after = energy(y_grid[0], y_grid[1], a2, R)
    j_sw = float(energy(y_sw[0], y_sw[1], a2, R, SCALAR))
    t1 = np.linspace(0.0, t_sw, 400)
    y1 = sol1.sol(t1)
    return {
        "theta_switch": th_sw,
        "switch_time_s": t_sw,
        "switch_theta": float(y_sw[0]),
        "switch_theta_dot": float(y_sw[1]),
        "energy_after_switch": j_sw,
        "energy_after_switch_minus_J_minus1_over_R": (j_sw - s54["J_minus1"]) / R,
        "closest_approach": d_min,
        "closest_approach_time_s": t_min,
        "closest_approach_after_switch_s": t_min - t_sw,
        "time_below": time_below,
        "stay_below": stay_below,
        "spans_below": {k: [list(sp) for sp in v] for k, v in spans_below.items()},
        "returns_below": len(returns),
        "first_return_s": returns[0][0] if returns else None,
        "held": held,
        "exit": exit_info,
        "energy_drift_after": float(np.max(np.abs(j_after - j_sw)) / R),
        "t_end_s": float(sol2.t[-1]),
        "rtol": rtol,
        "atol": atol,
        "n_rhs_evals": int(sol1.nfev + sol2.nfev),
        "t": np.concatenate([t1, t_grid]),
        "theta": np.concatenate([y1[0], y_grid[0]]),
        "theta_dot": np.concatenate([y1[1], y_grid[1]]),
        "alpha": np.concatenate([np.full(t1.shape, a1), np.full(t_grid.shape, a2)]),
    }


# -- alpha <-> q/m --------------------------------------------------------------
def charge_table(alphas: Iterable[float] = (1.0, 3.0), params: SatelliteParams | None = None) -> list[dict[str, float]]:
    """Specific charge (C/kg, signed and magnitude) and charge per end mass (C) for each alpha (eq. 19)."""
    p = _params(params)
    rows = []
    for a in alphas:
        a = _check_alpha(a)
        qm = float(p.alpha_to_q_over_m(a))
        q = float(p.alpha_to_charge(a))
        rows.append(
            {"alpha": a, "q_over_m": qm, "abs_q_over_m": abs(qm), "charge_per_end_mass_C": q, "abs_charge_C": abs(q)}
        )
    return rows


# -- plots ----------------------------------------------------------------------
def _figure(width: float, height: float, dpi: int) -> Any:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'lorentz-gym[render]'") from exc
    fig = Figure(figsize=(width, height), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _save_png(fig: Any, path: str | Path) -> Path:
    """Save a figure as a small PNG (quantized to a 128-colour palette when Pillow is present)."""
    import io

    path = Path(path)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        path.write_bytes(buf.getvalue())
        return path
    buf.seek(0)
    with Image.open(buf) as img:
        img.convert("RGB").quantize(colors=128).save(path, format="PNG", optimize=True)
    return path


def _rate_limit(alpha: float, R: float) -> float:
    """Vertical half-range for a phase portrait, rad/s: 1.35 x the largest separatrix speed."""
    vals = [float(potential(t, alpha, R, SCALAR)) for t, _ in equilibria(alpha)]
    return max(1.35 * math.sqrt(2.0 * (max(vals) - min(vals))), 0.0025)


def plot_phase_portrait(
    alpha: float,
    path: str | Path,
    params: SatelliteParams | None = None,
    theta_over_pi: tuple[float, float] = (-0.1, 2.1),
    rate_max: float | None = None,
    dpi: int = 100,
) -> Path:
    """Phase portrait of eq. (20) at constant ``alpha`` as contours of the energy J, saved as a PNG.

    Axes as in the paper's Figs. 6-12: theta/pi horizontal, theta_dot (rad/s) vertical.
    J comes from :func:`lorentz_gym.physics.energy`; separatrices (the level sets through
    the unstable equilibria) are drawn thick in red; stable equilibria filled black,
    unstable open red (the paper's convention). Returns the path written.
    """
    a = _check_alpha(alpha)
    p = _params(params)
    R = p.R
    wmax = _rate_limit(a, R) if rate_max is None else float(rate_max)
    th = np.linspace(theta_over_pi[0] * math.pi, theta_over_pi[1] * math.pi, 661)
    w = np.linspace(-wmax, wmax, 441)
    TH, W = np.meshgrid(th, w)
    J = energy(TH, W, a, R)
    eqs = equilibria(a, p)
    sep_levels = sorted({round(float(potential(t, a, R, SCALAR)) / R, 12) * R for t, k in eqs if k == UNSTABLE})
    fig = _figure(7.0, 4.4, dpi)
    ax = fig.add_subplot(1, 1, 1)
    levels = np.linspace(float(J.min()), float(J.max()), 22)[1:-1]
    ax.contour(TH / math.pi, W, J / R, levels=levels / R, colors="0.55", linewidths=0.7, linestyles="solid")
    if sep_levels:
        ax.contour(TH / math.pi, W, J / R, levels=[s / R for s in sep_levels], colors="tab:red", linewidths=1.8,
                   linestyles="solid")  # fmt: skip
    ax.plot([], [], color="tab:red", lw=1.8, label="separatrix (J at unstable equilibria)")
    ax.plot([], [], color="0.55", lw=0.7, label="J = const")
    for k in range(-1, 3):
        for t, kind in eqs:
            x = (t + k * TWO_PI) / math.pi
            if theta_over_pi[0] - 1e-9 <= x <= theta_over_pi[1] + 1e-9:
                if kind == STABLE:
                    ax.plot(x, 0.0, "o", ms=7, mfc="black", mec="black", zorder=5)
                else:
                    ax.plot(x, 0.0, "o", ms=7, mfc="white", mec="tab:red", mew=1.8, zorder=5)
    ax.plot([], [], "o", mfc="black", mec="black", ls="none", label="stable (centre)")
    ax.plot([], [], "o", mfc="white", mec="tab:red", mew=1.8, ls="none", label="unstable")
    ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)
    ax.set_xlim(*theta_over_pi)
    ax.set_ylim(-wmax, wmax)
    ax.set_xlabel(r"$\theta/\pi$")
    ax.set_ylabel(r"$\dot\theta$ (rad/s)")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    fig_no = _FIG_NUMBERS.get(a)
    title = f"Fig. {fig_no} (reproduced): " if fig_no else ""
    ax.set_title(f"{title}phase portrait, $\\alpha$ = {a:g}  (R = {R:.3e} s$^{{-2}}$)")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.9)
    fig.tight_layout()
    return _save_png(fig, path)


def plot_manoeuvre(
    path: str | Path,
    sim: dict[str, Any],
    sim_paper: dict[str, Any] | None = None,
    params: SatelliteParams | None = None,
    dpi: int = 100,
) -> Path:
    """Fig. 13 reproduced: curve 1 (alpha = 3 through (pi, 0.0015)), curve 2 (alpha = -1 through
    (5 pi/3, 0)), point 1 (the crossing theta1), point 2 (the target), the paper's printed theta1,
    and the simulated path(s) from :func:`simulate_manoeuvre`. Returns the path written."""
    p = _params(params)
    R = p.R
    s = section54(p)
    th = np.linspace(0.0, TWO_PI, 721)
    wmax = 0.0062
    w = np.linspace(-wmax, wmax, 481)
    ytop = 0.0092  # room for the legend above the curves
    TH, W = np.meshgrid(th, w)
    fig = _figure(7.6, 4.8, dpi)
    ax = fig.add_subplot(1, 1, 1)
    ax.contour(TH / math.pi, W, energy(TH, W, 3.0, R) - s["J3"], levels=[0.0], colors="tab:blue", linewidths=1.4)
    ax.contour(
        TH / math.pi, W, energy(TH, W, -1.0, R) - s["J_minus1"], levels=[0.0], colors="tab:orange", linewidths=1.4
    )
    ax.plot([], [], color="tab:blue", label=r"curve 1: $\alpha=3$, $J=J_3$")
    ax.plot([], [], color="tab:orange", label=r"curve 2: $\alpha=-1$, $J=J_{-1}$")

    def path_until_exit(sim_: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        t, x, v = sim_["t"], sim_["theta"], sim_["theta_dot"]
        stop = sim_["closest_approach_time_s"] + 0.5 * (sim_["closest_approach_time_s"] - sim_["switch_time_s"])
        keep = (t <= stop) & (x <= TWO_PI)
        return x[keep], v[keep]

    if sim_paper is not None:
        x, v = path_until_exit(sim_paper)
        ax.plot(x / math.pi, v, "--", color="0.35", lw=1.2, label=r"simulated, switch at printed $\theta_1$ (eq. 30)")
    x, v = path_until_exit(sim)
    ax.plot(x / math.pi, v, color="black", lw=1.0, label=r"simulated, switch at derived $\theta_1$ (event)")
    ax.plot(MANOEUVRE_START[0] / math.pi, MANOEUVRE_START[1], "s", color="black", ms=5, label="start (pi, 0.0015)")
    ax.plot(s["theta1"] / math.pi, s["rate_at_theta1"], "o", ms=8, mfc="tab:green", mec="black",
            label=f"point 1: $\\theta_1$ = {s['theta1_over_pi']:.4f}$\\pi$ (eq. 29)")  # fmt: skip
    ax.plot(s["theta1_paper"] / math.pi, s["rate_at_theta1_paper_curve1"], "D", ms=6, mfc="white", mec="tab:purple",
            mew=1.5, label=f"printed eq. 30: {s['theta1_paper_over_pi']:.4f}$\\pi$")  # fmt: skip
    ax.plot(MANOEUVRE_TARGET / math.pi, 0.0, "o", ms=8, mfc="white", mec="tab:red", mew=1.8,
            label=r"point 2: target $(5\pi/3, 0)$ (saddle of $\alpha=-1$)")  # fmt: skip
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.set_xlim(0.0, 2.0)
    ax.set_ylim(-wmax, ytop)
    ax.set_xlabel(r"$\theta/\pi$")
    ax.set_ylabel(r"$\dot\theta$ (rad/s)")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    ax.set_title(r"Fig. 13 (reproduced): switching $\alpha$ = 3 $\to$ $-1$ at the crossing of the two curves")
    ax.legend(loc="upper center", fontsize=7, framealpha=0.95, ncol=2)
    fig.tight_layout()
    return _save_png(fig, path)


# -- the report -----------------------------------------------------------------
def _agrees_at_printed_precision(value: float, paper: float, sig: int) -> bool:
    return f"{value:.{sig - 1}e}" == f"{paper:.{sig - 1}e}"


def _scalars(sim: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in sim.items() if not isinstance(v, np.ndarray)}


def _stability(alphas: Iterable[float], params: SatelliteParams) -> dict[str, list[dict[str, Any]]]:
    return {
        f"{a:g}": [{"theta": t, "theta_over_pi": t / math.pi, "kind": k} for t, k in equilibria(a, params)]
        for a in alphas
    }


def reproduce(
    out_dir: str | Path,
    params: SatelliteParams | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Regenerate sections 5.2-5.4: Figs. 6-13 as PNGs, ``report.json`` and ``report.md`` in ``out_dir``.

    Returns the report dict (the content of ``report.json``). ``progress`` (e.g. ``print``)
    gets one line per figure.
    """
    p = _params(params)
    say = progress or (lambda _msg: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s54 = section54(p)
    sim = simulate_manoeuvre(params=p)
    sim_paper = simulate_manoeuvre(theta_switch=s54["theta1_paper"], params=p)
    t_quad = arc_time(MANOEUVRE_START[0], s54["theta1"], s54["J3"], MANOEUVRE_ALPHA_BEFORE, p)
    t_quad_paper = arc_time(MANOEUVRE_START[0], s54["theta1_paper"], s54["J3"], MANOEUVRE_ALPHA_BEFORE, p)
    sweep = []
    for rtol, atol in ((1e-8, 1e-11), (1e-10, 1e-13), (1e-12, 1e-15)):
        r = simulate_manoeuvre(params=p, rtol=rtol, atol=atol, n_samples=10)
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
    charges = charge_table((1.0, 3.0), p)
    figures = []
    for a in TABLE1_ALPHAS:
        name = f"fig{_FIG_NUMBERS[a]:02d}_phase_alpha_{a:+g}.png".replace("+", "p").replace("-", "m")
        plot_phase_portrait(a, out / name, p)
        figures.append(name)
        say(f"  Fig. {_FIG_NUMBERS[a]:>2} (alpha = {a:+g}) -> {out / name}")
    plot_manoeuvre(out / "fig13_manoeuvre.png", sim, sim_paper, p)
    figures.append("fig13_manoeuvre.png")
    say(f"  Fig. 13 (manoeuvre)    -> {out / 'fig13_manoeuvre.png'}")

    values = {
        "R": s54["R"],
        "J3": s54["J3"],
        "J_minus1": s54["J_minus1"],
        "q_over_m_alpha1": charges[0]["abs_q_over_m"],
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
    cmp1 = compare_table1(p)
    lin = {f"{a:g}": linear_coefficients(a, p) for a in (1.0, 0.0, -1.0)}
    report: dict[str, Any] = {
        "paper": "H. Yamakawa, S. Hachiyama, M. Bando, Attitude dynamics of a pendulum-shaped charged satellite, "
        "Acta Astronautica 70 (2012) 77-84",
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
        "checks": checks,
        "table1": cmp1,
        "table1_all_agree": all(r["agree"] for r in cmp1),
        "linearization": lin,
        "stability": _stability(TABLE1_ALPHAS, p),
        "figures": figures,
    }
    report["findings"] = _findings(report)
    (out / "report.json").write_text(json.dumps(report, indent=2, sort_keys=False) + "\n")
    (out / "report.md").write_text(render_report_md(report))
    return report


def _findings(r: dict[str, Any]) -> list[str]:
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
        "With the paper's B0 < 0, a positive alpha needs a negative "
        "charge on end A (the paper quotes the magnitude).",
    ]


def _fmt_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def render_report_md(r: dict[str, Any]) -> str:
    """The Markdown report (GitHub-readable) for a report dict from :func:`reproduce`."""
    s, m, mp = r["section54"], r["manoeuvre"], r["manoeuvre_paper_theta1"]
    pi = math.pi
    parts = [
        "# Reproduction of Yamakawa, Hachiyama & Bando (2012), sections 5.2-5.4",
        "",
        f"Paper: {r['paper']}. Generated by `lorentz-gym reproduce` from `lorentz_gym.analysis`; every number "
        "below is computed by that command from the physics core (`lorentz_gym.physics`).",
        "",
        "Parameters (section 5.3): "
        + ", ".join(f"{k} = {v:g}" for k, v in r["params"].items())
        + " (SI units: m^3/s^2, m, m/s, m, Wb m, kg).",
        "",
        "## Numbers of sections 5.3-5.4",
        "",
        _fmt_table(
            ["quantity", "paper (printed)", "reproduced", "relative difference", "agrees at printed precision"],
            [
                (
                    c["quantity"],
                    c["printed"],
                    f"{c['reproduced']:.6e} {c['unit']}",
                    f"{c['relative_difference']:+.2e}",
                    "yes" if c["agrees_at_printed_precision"] else "**no**",
                )
                for c in r["checks"]
            ]
            + [
                (
                    "theta1 (crossing, eq. 29)",
                    "theta1 ~ 5pi/4 = 3.9270 rad",
                    f"{s['theta1']:.6f} rad = {s['theta1'] / pi:.5f} pi",
                    f"{(s['theta1'] - 1.25 * pi) / (1.25 * pi):+.2e}",
                    "**no** (see findings)",
                ),
                (
                    "theta1 from printed eq. (30)",
                    "theta1 ~ 5pi/4 = 3.9270 rad",
                    f"{s['theta1_paper']:.6f} rad = {s['theta1_paper'] / pi:.5f} pi",
                    f"{(s['theta1_paper'] - 1.25 * pi) / (1.25 * pi):+.2e}",
                    "yes",
                ),
                ("q/m for alpha = 3", "-", f"{r['q_over_m_alpha3']:.4e} C/kg", "-", "-"),
                (
                    "charge per end mass, alpha = 1 / 3",
                    "-",
                    f"{r['charge_per_end_mass_alpha1_C']:.4e} C / {r['charge_per_end_mass_alpha3_C']:.4e} C",
                    "-",
                    "-",
                ),
            ],
        ),  # fmt: skip
        "",
        "## Findings",
        "",
    ]
    parts += [f"{i}. {f}" for i, f in enumerate(r["findings"], start=1)]
    parts += [
        "",
        "## Table 1: stability of the equilibria",
        "",
        "Computed by `lorentz_gym.analysis.equilibria` (Lyapunov stability from the potential; degenerate points by "
        "the first non-vanishing derivative of V) and compared cell by cell with the paper's Table 1.",
        "",
        _fmt_table(
            [
                "case",
                "alpha",
                "theta = 2n pi (paper / computed)",
                "theta = (2n+1) pi",
                "theta = theta_a",
                "theta_a / pi",
                "agree",
            ],
            [
                (
                    row["case"] + " " + row["condition"],
                    f"{row['alpha']:g}",
                    f"{row['paper']['2npi']} / {row['computed']['2npi']}",
                    f"{row['paper']['(2n+1)pi']} / {row['computed']['(2n+1)pi']}",
                    f"{row['paper']['theta_a']} / {row['computed']['theta_a']}",
                    ", ".join(f"{x:.4f}" for x in row["theta_a_over_pi"]) or "-",
                    "yes" if row["agree"] else "**no**",
                )
                for row in r["table1"]
            ],
        ),  # fmt: skip
        "",
        "Case (iv) also prints 'theta_a = n pi: stable' in the theta_a column; those points are the first two "
        "columns, and that claim is checked too.",
        "",
        "Linearization d2(dtheta)/dt2 + k dtheta = 0 (k = V''(theta_e); paper's eq. 25 coefficient at theta_a as "
        "printed):",
        "",
        _fmt_table(
            ["alpha", "theta_e / pi", "kind", "k (s^-2)", "eigenvalues (s^-1)", "eq. (25) printed coefficient"],
            [
                (
                    a,
                    f"{x['theta'] / pi:.4f}",
                    x["kind"],
                    f"{x['k']:+.4e}",
                    x["eigenvalues"],
                    f"{x['k_eq25_printed']:+.1e}" if "k_eq25_printed" in x else "-",
                )
                for a, rows in r["linearization"].items()
                for x in rows
            ],
        ),  # fmt: skip
        "",
        "## Phase portraits (Figs. 6-12)",
        "",
        "Contours of J (eq. 26) in the paper's axes; red: separatrices; filled black: stable; open red: unstable.",
        "",
    ]
    parts += [f"![{name}]({name})" for name in r["figures"][:-1]]
    parts += [
        "",
        "## The switching manoeuvre (section 5.4, Fig. 13)",
        "",
        f"Start (pi, 0.0015 rad/s) with alpha = 3 (curve 1, J3 = {s['J3']:.5e} s^-2); switch to alpha = -1 when theta "
        f"reaches theta1 (a `solve_ivp` event, DOP853, rtol = {m['rtol']:g}, atol = {m['atol']:g}); target "
        f"(5pi/3, 0) on curve 2 (J-1 = {s['J_minus1']:.5e} s^-2). d = sqrt(wrap(theta - 5pi/3)^2 + "
        f"(theta_dot/omega0)^2), omega0 = sqrt(R) = {s['omega0']:.4e} rad/s.",
        "",
        _fmt_table(
            ["", "switch at derived theta1", "switch at printed eq. (30) theta1"],
            [
                (
                    "switch angle",
                    f"{m['theta_switch']:.6f} rad ({m['theta_switch'] / pi:.5f} pi)",
                    f"{mp['theta_switch']:.6f} rad ({mp['theta_switch'] / pi:.5f} pi)",
                ),
                ("switch time (event)", f"{m['switch_time_s']:.4f} s", f"{mp['switch_time_s']:.4f} s"),
                (
                    "switch time (quadrature of the energy integral)",
                    f"{r['switch_time_quadrature_s']:.4f} s",
                    f"{r['switch_time_paper_theta1_quadrature_s']:.4f} s",
                ),
                ("rate at switch", f"{m['switch_theta_dot']:.6e} rad/s", f"{mp['switch_theta_dot']:.6e} rad/s"),
                (
                    "(J(alpha=-1) - J-1) / R after switch",
                    f"{m['energy_after_switch_minus_J_minus1_over_R']:+.2e}",
                    f"{mp['energy_after_switch_minus_J_minus1_over_R']:+.3f}",
                ),
                ("closest approach d", f"{m['closest_approach']:.3e}", f"{mp['closest_approach']:.4f}"),
                (
                    "time of closest approach",
                    f"{m['closest_approach_time_s']:.1f} s",
                    f"{mp['closest_approach_time_s']:.1f} s",
                ),
                (
                    "stay with d < 0.05 around the closest approach",
                    f"{m['stay_below']['0.05']:.0f} s",
                    f"{mp['stay_below']['0.05']:.0f} s",
                ),
                (
                    "stay with d < 0.01 around the closest approach",
                    f"{m['stay_below']['0.01']:.0f} s",
                    f"{mp['stay_below']['0.01']:.0f} s",
                ),
                (
                    "later visits with d < 0.05 (first at)",
                    f"{m['returns_below']} ({m['first_return_s'] or 0:.0f} s)",
                    f"{mp['returns_below']}",
                ),
                (
                    "held at the end?",
                    f"{'yes' if m['held'] else 'no'} (d = {m['exit']['d_at_end']:.2f} at t = {m['t_end_s']:.0f} s)",
                    f"{'yes' if mp['held'] else 'no'}",
                ),
                ("how it leaves", m["exit"].get("side", "-"), mp["exit"].get("side", "-")),
                (
                    "energy drift after switch, max abs(dJ)/R",
                    f"{m['energy_drift_after']:.1e}",
                    f"{mp['energy_drift_after']:.1e}",
                ),
            ],
        ),  # fmt: skip
        "",
        "The time spent near the saddle is set by how precisely the state lands on the stable manifold, i.e. by the "
        f"integration tolerance (saddle e-folding time 1/lambda = {1 / s['saddle_rate']:.0f} s):",
        "",
        _fmt_table(
            [
                "rtol",
                "atol",
                "(J - J-1)/R after switch",
                "closest approach d",
                "time after switch (s)",
                "stay d < 0.05 (s)",
                "stay d < 0.01 (s)",
                "leaves",
            ],
            [
                (
                    f"{w['rtol']:g}",
                    f"{w['atol']:g}",
                    f"{w['energy_after_switch_minus_J_minus1_over_R']:+.1e}",
                    f"{w['closest_approach']:.2e}",
                    f"{w['closest_approach_after_switch_s']:.0f}",
                    f"{w['stay_below_0.05_s']:.0f}",
                    f"{w['stay_below_0.01_s']:.0f}",
                    w["exit_side"],
                )
                for w in r["precision_sweep"]
            ],
        ),  # fmt: skip
        "",
        f"![{r['figures'][-1]}]({r['figures'][-1]})",
        "",
    ]
    return "\n".join(parts)
