"""Holding a small tolerance disk with discrete alpha levels: a lookahead over level sequences (issue 14).

Success needs ``d = sqrt(wrap(theta - theta*)^2 + v^2) <= success_tolerance`` (``v = theta_dot / omega0``)
at every control-step end from the capture step on (``agents.scoring``). With discrete levels the target
``(theta*, 0)`` is an equilibrium only of ``alpha* = -2 cos theta*``, generally not a level, so a hold must
alternate the levels ``alpha_lo < alpha* < alpha_hi`` that bracket it. One control step at ``alpha`` changes
the normalized rate by ``~ omega0 dt sin theta* (alpha* - alpha)`` (``omega0 dt = 0.0405`` at the default
``dt``; the core's RK4 gives that to 0.05 %) and the angle by ``~ omega0 dt v``, so the rate walks with
steps ``+a`` and ``-b``, ``a + b = omega0 dt |sin theta*| (alpha_hi - alpha_lo)``, inside an interval of
width ``2 tol``. A walk with incommensurate steps needs a width of about ``a + b``; commensurate ones less
(``a = b``: alternate, width ``a``). At the default tolerance (0.05; ``a + b <= 0.04``) any target can be held;
at 0.01 with the 7 default levels only some can.

:class:`SequenceHold` is the hold for that case: at each control step every sequence of ``depth`` (8) levels
from ``{alpha_lo, alpha_hi}`` is simulated with the nominal model (the core's
:func:`lorentz_gym.physics.rk4_step`, no copy) and the first level of the chosen sequence is applied (receding
horizon): among the sequences whose step ends all stay inside, the one ending nearest ``theta*`` (the walk
needs the disk's full width, which it has only near ``x = 0``); where none stays inside, the one ending
nearest the target state (it re-centres). :func:`holdable` is a constructive test: the same hold run on the
nominal model from ``(theta*, v0)`` for ``HOLD_TEST_STEPS`` control periods keeps every step end within the
tolerance for some start rate ``v0``. :func:`rate_jump` gives ``a + b``; the optimal policy reports targets
with ``a + b > 2 tol`` infeasible (``python -m agents.policies.hold_map`` compares the two per target).

:func:`needs_sequence_hold` says when this is used: discrete actions whose largest one-step rate jump,
``omega0 dt`` times the largest gap between neighbouring levels (``|sin theta*| <= 1``), reaches the tolerance.
At the default settings ``0.04 < 0.05``: not used, so the default results are unchanged. Nor for
``omega0 dt > MAX_OMEGA_DT`` (0.05, dt > 37 s at the default orbit): the argument needs the angle to move
little per step, and at dt 120 s the sliding mode holds targets beyond the bound.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import rk4_step, wrap_angle
from lorentz_gym.task import equilibrium_alpha

__all__ = ["HOLD_TEST_STEPS", "SequenceHold", "holdable", "needs_sequence_hold", "rate_jump"]

#: control periods of the nominal hold test (the default episode length)
HOLD_TEST_STEPS = 400
#: the rate-walk argument needs the angle to move little per step (``omega0 dt v``): checked at 0.0405
#: (dt 30 s: the criterion and the hold test agree on 36 of 37 targets); at 0.16 (dt 120 s) the sliding mode
#: holds targets with a rate jump 1.4 x the disk's width, so beyond this the module is not used
MAX_OMEGA_DT = 0.05


def needs_sequence_hold(config: EnvConfig) -> bool:
    """Whether the discrete hold must be the lookahead :class:`SequenceHold` (see the module docstring).

    True for discrete actions when ``omega0 dt`` times the largest gap between neighbouring levels (the
    largest one-step change of the normalized rate, ``|sin theta*| <= 1``) is at least ``success_tolerance``,
    and ``omega0 dt <= MAX_OMEGA_DT`` (the regime the rate-walk argument holds in; see there).
    """
    if config.action_type != "discrete" or config.omega0 * config.dt > MAX_OMEGA_DT:
        return False
    levels = np.sort(np.asarray(config.alpha_levels, dtype=np.float64))
    gap = float(np.diff(levels).max()) if levels.size > 1 else math.inf
    return config.omega0 * config.dt * gap >= config.success_tolerance


def rate_jump(config: EnvConfig, target: float) -> float:
    """``a + b``: how far apart one control step of ``alpha_lo`` and of ``alpha_hi`` put the normalized rate.

    Measured from ``(target, 0)`` with the nominal model (the core's rk4_step); the two levels bracket
    alpha* (:meth:`SequenceHold.bracket`). A hold inside the tolerance disk needs ``a + b <= 2 tol``
    (module docstring); :class:`agents.policies.optimal.OptimalPolicy` reports targets beyond it infeasible.
    """
    lo, hi = SequenceHold(config, depth=1).bracket(np.array([float(target)]))
    th = np.array([float(target)] * 2)
    _, td = rk4_step(th, np.zeros(2), np.array([lo[0], hi[0]]), config.R, config.dt, config.substeps)
    return float(abs(td[0] - td[1]) / config.omega0)


class SequenceHold:
    """Receding-horizon hold over the two levels bracketing alpha* (discrete actions, nominal model).

    ``depth`` control periods of lookahead (``2**depth`` sequences per state). Batched over states.
    """

    def __init__(self, config: EnvConfig, depth: int = 8) -> None:
        if config.action_type != "discrete":
            raise ValueError(f"SequenceHold needs action_type 'discrete', got {config.action_type!r}")
        if not 1 <= int(depth) <= 12:
            raise ValueError(f"depth must be in [1, 12], got {depth}")
        self.config, self.depth = config, int(depth)
        self.levels = np.sort(np.asarray(config.alpha_levels, dtype=np.float64))
        self.omega0 = config.omega0
        self._patterns = np.array(list(itertools.product((0, 1), repeat=self.depth)), dtype=np.int64)

    def bracket(self, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(alpha_lo, alpha_hi): the levels bracketing alpha* (the two nearest at the range's ends)."""
        a_star = np.clip(equilibrium_alpha(np.asarray(target, dtype=np.float64)), self.levels[0], self.levels[-1])
        i_hi = np.clip(np.searchsorted(self.levels, a_star, side="right"), 1, self.levels.size - 1)
        return self.levels[i_hi - 1], self.levels[i_hi]

    def __call__(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The level to apply for states (rad, rad/s) and targets (rad); batched."""
        return self.plan(theta, theta_dot, target)[0]

    def plan(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(level to apply, the largest step-end d of its best sequence) for states and targets; batched.

        A largest d above the tolerance means no sequence of the two levels keeps the next ``depth``
        step ends inside from this state (the caller may then steer back by another law).
        """
        cfg = self.config
        theta = np.atleast_1d(np.asarray(theta, dtype=np.float64))
        theta_dot = np.atleast_1d(np.asarray(theta_dot, dtype=np.float64))
        target = np.atleast_1d(np.asarray(target, dtype=np.float64))
        lo, hi = self.bracket(target)
        pat = self._patterns  # (S, depth)
        alphas = np.where(pat[None, :, :] == 1, hi[:, None, None], lo[:, None, None])  # (N, S, depth)
        th = np.repeat(theta[:, None], pat.shape[0], axis=1)
        td = np.repeat(theta_dot[:, None], pat.shape[0], axis=1)
        worst = np.zeros(th.shape)
        for k in range(self.depth):
            th, td = rk4_step(th, td, alphas[:, :, k], cfg.R, cfg.dt, cfg.substeps)
            d = np.hypot(wrap_angle(th - target[:, None]), td / self.omega0)
            worst = np.maximum(worst, d)
        # among the sequences that stay inside, the one ending nearest theta* (the rate walk needs the disk's
        # full width, which it has only near x = 0); where none stays inside (e.g. x near the disk's edge, where
        # the disk is too narrow for the walk), the one ending nearest the target state: it re-centres, leaving
        # the disk for a few steps, instead of sliding along its edge
        inside = worst <= cfg.success_tolerance
        x_end = np.abs(wrap_angle(th - target[:, None]))
        score = np.where(inside, x_end, np.inf)
        score = np.where(inside.any(axis=1, keepdims=True), score, np.hypot(x_end, td / self.omega0))
        best = np.argmin(score, axis=1)
        rows = np.arange(theta.shape[0])
        return alphas[rows, best, 0], worst[rows, best]


def holdable(
    config: EnvConfig, target: float, steps: int = HOLD_TEST_STEPS, depth: int = 8, starts: int = 41
) -> tuple[bool, float]:
    """(whether :class:`SequenceHold` keeps the nominal model within the tolerance, the best largest step-end d).

    The test runs the hold for ``steps`` control periods of the nominal model from ``starts`` states
    ``(target, v0)``, ``v0`` evenly spaced on ``[-0.95, 0.95] success_tolerance`` (the states a walk of
    rate jumps can hold need not include rest: at alpha* mid-gap it alternates between ``v = +-a/2``), and
    reports whether one of them stays inside, with the smallest of their largest distances.
    """
    tol = config.success_tolerance
    hold = SequenceHold(config, depth)
    v0 = np.linspace(-0.95 * tol, 0.95 * tol, int(starts))
    th = np.full(v0.shape, float(target))
    td = v0 * config.omega0
    tg = np.full(v0.shape, float(target))
    worst = np.zeros(v0.shape)
    for _ in range(int(steps)):
        a = hold(th, td, tg)
        th, td = rk4_step(th, td, a, config.R, config.dt, config.substeps)
        worst = np.maximum(worst, np.hypot(wrap_angle(th - tg), td / config.omega0))
        alive = worst <= tol
        if not alive.any():
            break
        th, td, tg, worst = th[alive], td[alive], tg[alive], worst[alive]
    return bool((worst <= tol).any()), float(worst.min())
