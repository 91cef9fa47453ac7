"""The section 5.4 switching manoeuvre integrated with scipy, and quadrature times on level sets.

:func:`simulate_manoeuvre` integrates the alpha = 3 -> -1 manoeuvre of Yamakawa, Hachiyama &
Bando (2012) with scipy's DOP853 (``solve_ivp``), switching at an event located exactly at the
crossing angle; :func:`arc_time` is the integration-free check of its times (quadrature of the
energy integral). The right-hand side, energy and distance are the physics core's
(:mod:`lorentz_gym.physics`); the section 5.4 numbers come from :mod:`lorentz_gym.paper`.
scipy is imported inside the functions.

Units: theta in rad, theta_dot in rad/s, t in s, R and J in s^-2; the distance d of
:func:`lorentz_gym.physics.distance` is dimensionless (angle error in rad, rate in units of
omega0 = sqrt(R)).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from lorentz_gym.paper import (
    MANOEUVRE_ALPHA_AFTER,
    MANOEUVRE_ALPHA_BEFORE,
    MANOEUVRE_START,
    MANOEUVRE_TARGET,
    resolve_params,
    section54,
)
from lorentz_gym.physics import (
    SCALAR,
    SatelliteParams,
    angular_acceleration,
    distance,
    energy,
    potential,
    rhs,
    wrap_angle,
)
from lorentz_gym.validate import finite_real, integer_in_range

__all__ = ["arc_time", "simulate_manoeuvre"]


def arc_time(
    theta_from: float, theta_to: float, J: float, alpha: float, params: SatelliteParams | None = None
) -> float:
    """Time (s) to go from ``theta_from`` to ``theta_to`` (rad) on the level set J (s^-2) at constant alpha.

    Quadrature of the energy integral, t = int d theta / sqrt(2 (J - V(theta))) with V the core's
    :func:`lorentz_gym.physics.potential`: an integration-free check of simulated times. The
    rate must not vanish on the open interval (no turning point inside).
    """
    from scipy.integrate import quad

    R = resolve_params(params).R
    a = finite_real("alpha", alpha)
    theta_from = finite_real("theta_from", theta_from, unit="rad")
    theta_to = finite_real("theta_to", theta_to, unit="rad")
    J = finite_real("J", J, unit="s^-2")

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
    default: the derived crossing theta1 of :func:`lorentz_gym.paper.section54`; an event of ``solve_ivp``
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

    p = resolve_params(params)
    R, w0 = p.R, p.omega0
    s54 = section54(p)
    th_start, rate_start = MANOEUVRE_START
    if theta_switch is None:
        th_sw = s54["theta1"]
    else:  # strictly between the start pi and the target 5 pi/3
        th_sw = finite_real(
            "theta_switch", theta_switch, low=th_start, high=MANOEUVRE_TARGET, low_open=True, high_open=True, unit="rad"
        )
    t_after = finite_real("t_after", t_after, low=0.0, low_open=True, unit="s")
    rtol = finite_real("rtol", rtol, low=0.0, low_open=True)
    atol = finite_real("atol", atol, low=0.0, low_open=True)
    n_samples = integer_in_range("n_samples", n_samples, 2)
    if isinstance(thresholds, (str, bytes)) or not isinstance(thresholds, Sequence) or not thresholds:
        raise ValueError(f"thresholds must be a non-empty sequence of distances > 0, got {thresholds!r}")
    thresholds = [finite_real("thresholds", thr, low=0.0, low_open=True) for thr in thresholds]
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
