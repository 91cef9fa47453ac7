r"""Charge realism: alpha <-> specific charge <-> charge per end mass <-> sphere potential <-> current.

Pure functions (math only) over :class:`lorentz_gym.physics.SatelliteParams`:

* |q/m| (C/kg) for a charge ratio alpha: eq. (19), |alpha| 3 mu a / (2 v_rel |B0|);
* the charge on one end mass, q = (q/m) m (C);
* the surface potential of a conducting sphere of radius r holding that
  charge, V = q / (4 pi eps0 r) (V), a lower bound on what the end body must
  withstand (any other shape of the same size has a smaller capacitance);
* the current that changes the charge of one end from alpha1's to alpha2's in
  a time t, I = |q2 - q1| / t (A).

``python -m lorentz_gym.charge`` prints the table (markdown) from these
functions; ``--help`` for the options. At the default (paper) parameters, a
0.5 m sphere per end and a 30 s switch (one control step), it prints
(``tests/test_charge.py`` checks that this copy is the generated one)::

    | α | \|q/m\| (C/kg) | \|q\| per 25 kg end (mC) | potential of a 0.5 m sphere (MV) | current 0 → α in 30 s (µA) | current −α → +α in 30 s (µA) |
    |---|---|---|---|---|---|
    | 0.01 | 3.15e-07 | 0.00788 | 0.142 | 0.263 | 0.525 |
    | 0.03 | 9.46e-07 | 0.0236 | 0.425 | 0.788 | 1.58 |
    | 0.1 | 3.15e-06 | 0.0788 | 1.42 | 2.63 | 5.25 |
    | 0.3 | 9.46e-06 | 0.236 | 4.25 | 7.88 | 15.8 |
    | 1 | 3.15e-05 | 0.788 | 14.2 | 26.3 | 52.5 |
    | 3 | 9.46e-05 | 2.36 | 42.5 | 78.8 | 158 |

    Eq. (19) with v_rel = 7112 m/s, |B0| = 8e+15 Wb m, a = 3 m, mu = 3.986e+14 m^3/s^2. The paper's feasible |q/m| = 1e-08 to 1e-06 C/kg is α = 0.00032 to 0.032.

So alpha = 3, the paper's control authority, is tens of megavolts on each end;
``alpha_max = 0.3`` (``benchmarks/low_charge.py``) is about 4 MV; the paper's
own feasible range is alpha <= 0.03.
"""  # noqa: E501 (the generated table's rows)

from __future__ import annotations

import argparse
import math
import numbers
import sys
from collections.abc import Iterable, Sequence
from typing import Any

from lorentz_gym.physics import SatelliteParams

__all__ = [
    "EPSILON_0",
    "PAPER_FEASIBLE_Q_OVER_M",
    "specific_charge",
    "alpha_for_specific_charge",
    "charge_per_end",
    "sphere_capacitance",
    "sphere_potential",
    "switching_current",
    "charge_table",
    "format_charge_table",
    "main",
]

#: Vacuum permittivity, F/m (CODATA 2018).
EPSILON_0 = 8.8541878128e-12

#: The specific charges (C/kg) the paper (section 1) calls feasible for a satellite: 1e-8 to 1e-6.
PAPER_FEASIBLE_Q_OVER_M = (1e-8, 1e-6)


def _finite(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _positive(name: str, value: Any) -> float:
    v = _finite(name, value)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def _params(params: SatelliteParams | None) -> SatelliteParams:
    return SatelliteParams() if params is None else params


def specific_charge(alpha: float, params: SatelliteParams | None = None) -> float:
    """|q/m| (C/kg) of each end mass for the charge ratio ``alpha`` (eq. 19 with ``params.v_rel``)."""
    return abs(float(_params(params).alpha_to_q_over_m(_finite("alpha", alpha))))


def alpha_for_specific_charge(q_over_m: float, params: SatelliteParams | None = None) -> float:
    """|alpha| for a specific charge |q/m| (C/kg) of the end masses (eq. 19)."""
    return abs(float(_params(params).q_over_m_to_alpha(_finite("q_over_m", q_over_m))))


def charge_per_end(alpha: float, params: SatelliteParams | None = None) -> float:
    """|q| (C) on one end mass (``params.end_mass`` kg) for ``alpha``."""
    p = _params(params)
    return specific_charge(alpha, p) * p.end_mass


def sphere_capacitance(radius: float) -> float:
    """Self-capacitance 4 pi eps0 r (F) of an isolated conducting sphere of ``radius`` (m)."""
    return 4.0 * math.pi * EPSILON_0 * _positive("radius", radius)


def sphere_potential(charge: float, radius: float) -> float:
    """Surface potential q / (4 pi eps0 r) (V) of a sphere of ``radius`` (m) holding ``charge`` (C)."""
    return _finite("charge", charge) / sphere_capacitance(radius)


def switching_current(
    alpha_from: float, alpha_to: float, switch_time: float, params: SatelliteParams | None = None
) -> float:
    """Mean current (A) that moves one end's charge from ``alpha_from``'s to ``alpha_to``'s in ``switch_time`` s.

    Signed alphas: a reversal from +alpha to -alpha moves twice the charge of 0 -> alpha.
    """
    p = _params(params)
    dq = (_finite("alpha_to", alpha_to) - _finite("alpha_from", alpha_from)) / p.q_over_m_to_alpha(1.0) * p.end_mass
    return abs(dq) / _positive("switch_time", switch_time)


def charge_table(
    alphas: Iterable[float] = (0.01, 0.03, 0.1, 0.3, 1.0, 3.0),
    radius: float = 0.5,
    switch_time: float = 30.0,
    params: SatelliteParams | None = None,
) -> list[dict[str, float]]:
    """One row per alpha: |q/m| (C/kg), |q| per end (C), sphere potential (V), currents (A).

    ``radius`` (m) of the sphere holding one end's charge; ``switch_time`` (s)
    for the currents 0 -> alpha and -alpha -> +alpha (the default 30 s is one
    control step of ``LorentzPendulum-v0``).
    """
    p = _params(params)
    r = _positive("radius", radius)
    ts = _positive("switch_time", switch_time)
    rows = []
    for a in alphas:
        q = charge_per_end(a, p)
        rows.append(
            {
                "alpha": float(a),
                "q_over_m_C_per_kg": specific_charge(a, p),
                "charge_per_end_C": q,
                "sphere_radius_m": r,
                "sphere_potential_V": sphere_potential(q, r),
                "switch_time_s": ts,
                "current_0_to_alpha_A": switching_current(0.0, a, ts, p),
                "current_reversal_A": switching_current(-a, a, ts, p),
            }
        )
    return rows


def format_charge_table(rows: Sequence[dict[str, float]], params: SatelliteParams | None = None) -> str:
    """The rows of :func:`charge_table` as a markdown table, with a note on the paper's feasible range."""
    p = _params(params)
    if not rows:
        raise ValueError("rows must not be empty")
    r, ts = rows[0]["sphere_radius_m"], rows[0]["switch_time_s"]
    lines = [
        f"| α | \\|q/m\\| (C/kg) | \\|q\\| per {p.end_mass:g} kg end (mC) | potential of a {r:g} m sphere (MV) "
        f"| current 0 → α in {ts:g} s (µA) | current −α → +α in {ts:g} s (µA) |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['alpha']:g} | {row['q_over_m_C_per_kg']:.3g} | {row['charge_per_end_C'] * 1e3:.3g} "
            f"| {row['sphere_potential_V'] * 1e-6:.3g} | {row['current_0_to_alpha_A'] * 1e6:.3g} "
            f"| {row['current_reversal_A'] * 1e6:.3g} |"
        )
    lo, hi = PAPER_FEASIBLE_Q_OVER_M
    lines.append("")
    lines.append(
        f"Eq. (19) with v_rel = {p.v_rel:g} m/s, |B0| = {abs(p.B0):g} Wb m, a = {p.a:g} m, mu = {p.mu:g} m^3/s^2. "
        f"The paper's feasible |q/m| = {lo:g} to {hi:g} C/kg is α = {alpha_for_specific_charge(lo, p):.2g} to "
        f"{alpha_for_specific_charge(hi, p):.2g}."
    )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m lorentz_gym.charge``: print the charge table (markdown); bad input: one line, exit 2."""
    parser = argparse.ArgumentParser(prog="python -m lorentz_gym.charge", description=__doc__.splitlines()[0])
    parser.add_argument("--alphas", default="0.01,0.03,0.1,0.3,1,3", help="comma-separated alphas")
    parser.add_argument("--radius", type=float, default=0.5, help="sphere radius, m (default 0.5)")
    parser.add_argument("--switch-time", type=float, default=30.0, help="switching time, s (default 30)")
    args = parser.parse_args(argv)
    try:
        alphas = [float(x) for x in args.alphas.split(",") if x.strip()]
        if not alphas:
            raise ValueError("--alphas must list at least one alpha")
        print(format_charge_table(charge_table(alphas, args.radius, args.switch_time)))
    except ValueError as exc:
        print(f"python -m lorentz_gym.charge: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
