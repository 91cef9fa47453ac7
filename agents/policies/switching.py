"""Switching policies: the paper's open-loop manoeuvre and a closed-loop energy-switching heuristic.

Notation (all policies): ``theta`` pitch (rad), ``theta_dot`` its rate (rad/s),
``v = theta_dot / omega0`` the normalized rate, ``theta*`` the target,
``s = sin theta*``, ``c = cos theta*``, ``alpha* = -2 c`` the only charge ratio
for which ``(theta*, 0)`` is an equilibrium, ``x = wrap(theta - theta*)``. The
dynamics (eq. 20) are ``theta'' = -R sin theta (2 cos theta + alpha)`` and the
energy at a fixed ``alpha`` (eq. 26) is
``J_alpha = theta_dot^2 / 2 + R sin^2 theta + alpha R (1 - cos theta)``; for
another applied alpha it changes at ``dJ_alpha/dt = R theta_dot sin theta (alpha_ref - alpha)``.
See ``agents/policies/README.md`` for the derivations.
"""

from __future__ import annotations

import math

import numpy as np

from agents.policies.base import Policy
from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import energy, rk4_step, wrap_angle
from lorentz_gym.task import equilibrium_alpha, target_energy_error

__all__ = ["EnergySwitchingPolicy", "HoldController", "PaperSwitchingPolicy"]

TWO_PI = 2.0 * math.pi


def _sign(x: np.ndarray) -> np.ndarray:
    """sign with sign(0) = +1."""
    return np.where(x >= 0.0, 1.0, -1.0)


class _Quantizer:
    """Maps continuous alpha commands to available alphas.

    Continuous action: clip to [-alpha_max, alpha_max]. Discrete: a relay
    between the two levels bracketing a reference alpha (``alpha_ref``, e.g.
    alpha*) while the command lies between them (sliding mode about the
    reference: the level above if the command is above the reference, the
    level below otherwise), and the nearest level outside that bracket.
    """

    def __init__(self, levels: np.ndarray | None, alpha_min: float, alpha_max: float) -> None:
        self.levels = None if levels is None else np.sort(levels)
        self.alpha_min, self.alpha_max = alpha_min, alpha_max

    def __call__(self, command: np.ndarray, alpha_ref: np.ndarray) -> np.ndarray:
        command = np.clip(command, self.alpha_min, self.alpha_max)
        if self.levels is None:
            return command
        lv = self.levels
        nearest = lv[np.abs(command[:, None] - lv).argmin(axis=1)]
        ref = np.clip(alpha_ref, lv[0], lv[-1])
        i_hi = np.clip(np.searchsorted(lv, ref, side="left"), 0, len(lv) - 1)
        hi = lv[i_hi]
        lo = np.where(hi > ref, lv[np.maximum(i_hi - 1, 0)], hi)
        bracketed = (command >= lo) & (command <= hi) & (hi > lo)
        relay = np.where(command > ref, hi, lo)
        return np.where(bracketed, relay, nearest)


class HoldController:
    """Holds the (generally unstable) equilibrium ``(theta*, 0)`` with PID feedback on alpha about alpha*.

    Linearizing eq. (20) about ``(theta*, 0, alpha*)`` in normalized time
    ``tau = omega0 t``, with ``u = alpha - alpha*``::

        x'' = 2 s^2 x - s u                     (s = sin theta*)

    so ``(theta*, 0)`` is a saddle (eigenvalues ``+-sqrt(2)|s|``) for every
    constant alpha, and the control enters with gain ``-s``. An unknown
    actuator gain ``g`` (applied ``g alpha``) adds the constant torque
    ``-s (g - 1) alpha*`` (and scales the loop gain), which a PD law only
    counters with a steady offset ``x = -s (g - 1) alpha* / (g w^2 + 2 s^2 (g - 1))``
    (0.10 rad at g = 1.1 for theta* = 5pi/3). Continuous alpha therefore gets
    integral action, ``u = k_p x + k_d v + b`` with ``db/dtau = k_i x``: the
    closed loop ``x''' + s k_d x'' + (s k_p - 2 s^2) x' + s k_i x = 0`` has the
    poles of ``(lambda^2 + 2 zeta w lambda + w^2)(lambda + p)`` for::

        k_p = (2 s^2 + w^2 + 2 zeta w p) / s,   k_d = (2 zeta w + p) / s,   k_i = w^2 p / s

    (all three carry the sign of ``s``; ``|s|`` floored at ``s_floor``). At
    rest ``b = alpha* (1/g - 1)``: the bias cancels the gain error and ``x -> 0``.
    ``p = 0`` gives the PD law with the poles ``lambda^2 + 2 zeta w lambda + w^2``.

    Discretization (one call per control period ``dt``, ``d tau = omega0 dt``):
    ``b <- b + k_i x d tau`` before the command is formed, then
    ``alpha = clip(alpha* + k_p x + k_d v + b, alpha_min, alpha_max)``.

    Anti-windup at the alpha bounds, two parts: conditional integration (no
    integration step that pushes an already saturated command further out),
    and clamping of the integrator's own share: when the command lies past a
    bound with ``b`` pushing it there, ``b`` is cut back (never past 0) so that
    ``alpha* + k_p x + k_d v + b`` sits on the bound. So after every call
    ``alpha = clip(alpha* + k_p x + k_d v + b)`` with ``b`` never holding the
    command past a bound (only the PD part can): once the PD part returns
    inside, the command leaves the bound at the next step. ``b`` is also
    kept within ``[alpha_min - alpha*, alpha_max - alpha*]``.

    Discrete levels: the sliding mode of :meth:`sliding_level` (the levels
    bracketing alpha* near ``sigma = 0``), which needs no integrator (the relay
    finds the duty cycle the plant needs); the bias stays 0.
    """

    def __init__(
        self,
        config: EnvConfig,
        w: float = 1.6,
        zeta: float = 0.9,
        p: float = 0.8,
        s_floor: float = 0.05,
    ) -> None:
        self.config = config
        self.w, self.zeta, self.p, self.s_floor = w, zeta, p, s_floor
        self.omega0 = config.omega0
        self.dtau = config.dt * config.omega0  # control period in normalized time
        if config.action_type == "continuous":
            levels, lo, hi = None, -config.alpha_max, config.alpha_max
        else:
            levels = np.asarray(config.alpha_levels, dtype=np.float64)
            lo, hi = float(levels.min()), float(levels.max())
        self.levels, self.alpha_min, self.alpha_max = levels, lo, hi
        self.quantize = _Quantizer(levels, lo, hi)

    def _s_eff(self, target: np.ndarray) -> np.ndarray:
        s = np.sin(target)
        return np.where(np.abs(s) < self.s_floor, self.s_floor * _sign(s), s)

    def gains(self, target: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(k_p, k_d, k_i) for targets (rad); per rad, per omega0 and per rad of normalized time."""
        s = self._s_eff(np.asarray(target, dtype=np.float64))
        w, zeta, p = self.w, self.zeta, self.p
        kp = (2.0 * s * s + w * w + 2.0 * zeta * w * p) / s
        kd = (2.0 * zeta * w + p) / s
        ki = w * w * p / s
        return kp, kd, ki

    def pd_command(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """``alpha* + k_p x + k_d v``: the command without the integrator (not saturated)."""
        kp, kd, _ = self.gains(target)
        x = wrap_angle(theta - target)
        v = theta_dot / self.omega0
        return equilibrium_alpha(target) + kp * x + kd * v

    def command(
        self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray, bias: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """The continuous command ``alpha* + k_p x + k_d v + bias`` (not yet saturated)."""
        return self.pd_command(theta, theta_dot, target) + bias

    def step(
        self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray, bias: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """One control period of the hold: (alpha to apply, new integrator bias).

        Continuous: the PID law with anti-windup (see the class docstring).
        Discrete: the sliding-mode level; the bias is returned unchanged.
        """
        bias = np.asarray(bias, dtype=np.float64)
        if self.levels is not None:
            return self.sliding_level(theta, theta_dot, target), bias
        lo, hi = self.alpha_min, self.alpha_max
        pd = self.pd_command(theta, theta_dot, target)
        _, _, ki = self.gains(target)
        db = ki * wrap_angle(theta - target) * self.dtau
        raw = pd + bias
        blocked = ((raw >= hi) & (db > 0.0)) | ((raw <= lo) & (db < 0.0))
        a_star = equilibrium_alpha(target)
        b = np.clip(np.where(blocked, bias, bias + db), lo - a_star, hi - a_star)
        raw = pd + b
        # the integrator's share never holds the command past a bound
        b = np.where((raw > hi) & (b > 0.0), np.maximum(hi - pd, 0.0), b)
        b = np.where((raw < lo) & (b < 0.0), np.minimum(lo - pd, 0.0), b)
        return np.clip(pd + b, lo, hi), b

    def __call__(
        self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray, bias: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """The alpha to apply for a given bias, without integrating (memoryless use).

        The saturated ``command`` (continuous) or the sliding-mode level (discrete).
        """
        if self.levels is None:
            return np.clip(self.command(theta, theta_dot, target, bias), self.alpha_min, self.alpha_max)
        return self.sliding_level(theta, theta_dot, target)

    def sliding_level(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Discrete levels: the level whose one-step prediction brings ``sigma = lambda x + v`` nearest 0.

        ``lambda = (2 s^2 + w^2) / (2 zeta w)`` (the PD design's ``k_p / k_d``; on
        ``sigma = 0`` the error decays as ``exp(-lambda tau)``). The prediction
        uses the nominal model (the core's rk4_step); far from ``sigma = 0`` this
        picks the extreme levels, near it the levels bracketing alpha*, so it
        slides without the false equilibria that rounding a PD command to the
        nearest level creates.
        """
        cfg = self.config
        s_eff = self._s_eff(target)
        lam = (2.0 * s_eff * s_eff + self.w * self.w) / (2.0 * self.zeta * self.w)
        lv = self.levels
        th1, td1 = rk4_step(theta[:, None], theta_dot[:, None], lv[None, :], cfg.R, cfg.dt, cfg.substeps)
        sigma = lam[:, None] * wrap_angle(th1 - target[:, None]) + td1 / self.omega0
        return lv[np.abs(sigma).argmin(axis=1)]


class EnergySwitchingPolicy(Policy):
    """Closed-loop energy switching to the target's separatrix, then feedback hold (memory: the hold's integrator).

    Saddle targets (``|sin theta*| >= s_pole``). About alpha* the potential has
    two saddles, ``theta*`` and its mirror ``-theta*``, at the same level
    ``J*_sep = R (1 - c)^2``; the level set is the separatrix: in each of the two
    wells one branch flows into ``theta*`` and the other into ``-theta*``. With
    ``e = (J* - J*_sep) / R`` (obs index 7 is ``tanh(e)``),
    ``de/dtau = v sin theta (alpha* - alpha)``, and the law::

        alpha = alpha* + 10 sat((e - e_ref) / e_band) sat(v sin theta / vs_band)   (saturated)

    (``sat`` clips to [-1, 1]; ``e_band = 0.05``, ``vs_band = 0.02``) drives
    ``e`` to ``e_ref``, bang-bang far from it. ``e_ref = 0`` when the state moves
    toward ``theta*`` within its well (the right branch: at ``e = 0`` it then
    lies on the stable manifold of ``theta*``); otherwise ``e_ref = +margin``
    when rotating (``e > 0``: pass over the mirror saddle, after which the
    motion heads to ``theta*``) or ``-margin`` when oscillating (``e < 0``: turn
    around before the mirror saddle). Braking is capped while falling (see
    :meth:`energy_law`). Discrete levels: a relay between the two levels
    bracketing alpha* while the command lies between them, else the nearest level.

    Targets near 0 or pi (``|sin theta*| < s_pole``): the Lorentz torque
    ``-R alpha sin theta`` vanishes there. The reference becomes
    ``alpha_c = alpha_max`` (theta* near 0) or ``alpha_min`` (near pi), which
    makes the nearest of 0 / pi a centre (the only minimum of ``V_alpha_c``
    for ``|alpha_c| > 2``), and the same law with ``J_alpha_c`` drives the energy to
    ``J_alpha_c(theta*, 0)``: an oscillation whose turning points are ``theta*``
    and its mirror (bands 1e-4: bang-bang; braking capped at 0.8 of the
    falling acceleration). Since ``alpha_c`` is at the bound of the range,
    energy is removed only while moving toward the centre and added only while
    moving away. Targets within ``0.6 success_tolerance`` of the pole settle on
    the pole itself (``d -> |theta* - pole|``).

    *Approach zone* (``braking``, default on; saddle targets): where ``theta*`` lies ahead in the
    direction of motion within the same half-turn, the last arc is bang-bang with one switch:
    accelerate with one alpha bound, then ride the braking curve (the energy level through
    ``(theta*, 0)`` of a braking alpha that a 20 % weaker actuator still delivers, with 15 % to
    spare) to rest on the target; see :meth:`braking_arc`. It replaces riding the separatrix into
    the saddle (exponentially slow) by a finite-time arrival.

    With ``arc_across="all"`` (default) the zone also covers a ``theta*`` in the half-turn just beyond the
    pole ahead (a second curve piece before the pole, braking with the other bound: the DP's approach);
    ``"pole"``: only for targets near 0 / pi; ``"none"``: not. ``pole_arc`` (default on): the arc also
    for targets near 0 / pi (not those settled on the pole), replacing their pole law where it applies.

    ``approach_energy`` (default 0) is ``e_ref`` on the good branch: above 0 the motion passes
    the saddle with a rate ``sqrt(2 approach_energy)`` instead of riding the separatrix into it
    (a studied variant, see the README: faster only with a larger ``r_hold``, and less robust).

    Capture: within distance ``r_hold`` of ``(theta*, 0)`` (near the poles
    ``min(r_hold, |theta* - pole| / 2)``: the control gain changes sign across the
    pole) the :class:`HoldController` takes over. Memory (``state``, 2 columns per env): the
    hold's integrator bias and an in-hold flag; pass it back with ``episode_start``
    (``state=None``: bias 0, the PD part of the hold).
    """

    name = "energy-switching"
    #: memory per env: the hold's integrator bias (alpha units) and whether the last step was in the hold
    memory_size = 2

    def __init__(
        self,
        config: EnvConfig,
        e_band: float = 0.05,
        vs_band: float = 0.02,
        pole_e_band: float = 1e-4,
        pole_vs_band: float = 1e-4,
        margin: float = 0.1,
        brake_saddle: float = 1.0,
        brake_pole: float = 0.8,
        centre_fraction: float = 0.6,
        s_pole: float = 0.25,
        r_hold: float = 0.3,
        approach_energy: float = 0.0,
        braking: bool = True,
        braking_fraction: float = 0.85,
        braking_gain: float = 0.8,
        r_arc: float = 2.0,
        pole_arc: bool = True,
        arc_across: str = "all",
        hold: HoldController | None = None,
    ) -> None:
        super().__init__(config)
        if arc_across not in ("none", "pole", "all"):
            raise ValueError(f"arc_across must be one of 'none', 'pole', 'all', got {arc_across!r}")
        self.pole_arc, self.arc_across = bool(pole_arc), arc_across
        self.approach_energy = approach_energy
        self.braking, self.braking_fraction, self.braking_gain = braking, braking_fraction, braking_gain
        self.r_arc = r_arc
        self.e_band, self.vs_band = e_band, vs_band
        self.pole_e_band, self.pole_vs_band = pole_e_band, pole_vs_band
        self.margin, self.s_pole, self.r_hold = margin, s_pole, r_hold
        self.brake_saddle, self.brake_pole, self.centre_fraction = brake_saddle, brake_pole, centre_fraction
        self.hold = hold if hold is not None else HoldController(config)
        self.quantize = self.hold.quantize

    def initial_memory(self, n: int) -> np.ndarray:
        """Fresh memory rows: integrator bias 0, not engaged."""
        return np.zeros((n, self.memory_size))

    def _alpha(self, theta, theta_dot, target, obs, memory):
        alpha, memory[:, 0], memory[:, 1] = self.step(theta, theta_dot, target, memory[:, 0])
        return alpha, memory

    def energy_law(
        self,
        theta: np.ndarray,
        v: np.ndarray,
        alpha_ref: np.ndarray,
        excess: np.ndarray,
        brake: float,
        e_band: float,
        vs_band: float,
    ) -> np.ndarray:
        """Continuous alpha that drives the energy ``J_alpha_ref`` by ``-excess`` (normalized by R).

        ``alpha = alpha_ref + 10 sat(excess / e_band) sat(v sin theta / vs_band)``.
        Braking (energy removal, ``excess > 0``) while ``alpha_ref`` accelerates
        the motion ("falling") is capped at the fraction ``brake`` of the alpha
        change that would cancel the acceleration (``alpha -> -2 cos theta``,
        which makes ``theta`` an equilibrium): stronger braking reverses the
        motion before the well's bottom, and at low speed creates a sliding
        mode ``v ~ 0`` that removes no energy at all. While climbing, braking is
        not capped (it only moves the turning point down to the reference level).
        """
        sin_th = np.sin(theta)
        du = 10.0 * np.clip(excess / e_band, -1.0, 1.0) * np.clip(v * sin_th / vs_band, -1.0, 1.0)
        acc_ref = -sin_th * (2.0 * np.cos(theta) + alpha_ref)  # normalized theta'' at alpha_ref
        falling = acc_ref * v > 0.0
        cap = np.where(falling, brake * np.abs(-2.0 * np.cos(theta) - alpha_ref), np.inf)
        braking = excess > 0.0
        du = np.where(braking, np.sign(du) * np.minimum(np.abs(du), cap), du)
        return alpha_ref + du

    def alpha(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The alpha to command for states (theta [rad], theta_dot [rad/s]) and targets (rad); batched.

        Memoryless: the hold acts with integrator bias 0 (its PD part); :meth:`step` carries the bias.
        """
        theta = np.asarray(theta, dtype=np.float64)
        capture, in_hold, on_arc = self._capture(theta, theta_dot, target)
        return np.where(in_hold & ~on_arc, self.hold(theta, theta_dot, np.asarray(target, dtype=np.float64)), capture)

    def step(
        self,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        target: np.ndarray,
        bias: np.ndarray,
        final_approach: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(alpha, new integrator bias, in-hold-region flag as 0/1) for one control period; batched.

        The hold acts in the hold region, except (``final_approach``) on the braking arc until
        ``d <= r_arc success_tolerance``: the arc brings the state to rest on the target in finite
        time, where the hold's own transient from the region's edge takes ~1.3 tau. The hold's
        integrator runs only while the hold acts; otherwise the bias is kept (frozen) for the next entry.
        ``final_approach=False`` (the optimal policy's use): the hold acts in the whole region.
        """
        theta = np.asarray(theta, dtype=np.float64)
        theta_dot = np.asarray(theta_dot, dtype=np.float64)
        target = np.asarray(target, dtype=np.float64)
        bias = np.asarray(bias, dtype=np.float64)
        capture, in_hold, on_arc = self._capture(theta, theta_dot, target)
        use = in_hold & ~on_arc if final_approach else in_hold
        held, new_bias = self.hold.step(theta, theta_dot, target, bias)
        return (
            np.where(use, held, capture),
            np.where(use, new_bias, bias),
            in_hold.astype(np.float64),
        )

    def braking_arc(
        self,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        target: np.ndarray,
        direction: np.ndarray,
        to_target: np.ndarray,
        across: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(in the approach zone, alpha there): accelerate, then ride a braking curve into the target.

        Zone: ``theta*`` lies ahead in the direction of motion within the same half-turn (no 0 or pi
        between). ``alpha_b`` is the bound that decelerates the motion into ``theta*``, ``alpha_a``
        the other one. The curve is the energy level through the target of
        ``alpha_c = alpha* + kappa (g_min alpha_b - alpha*)``,
        ``sigma = (J_alpha_c(theta, theta_dot) - J_alpha_c(theta*, 0)) / R = 0``: ``alpha_c`` keeps
        sigma constant, so the curve ends at rest on ``theta*``, and any alpha changes it at
        ``d sigma / dtau = v sin theta (alpha_c - alpha)`` (up with ``alpha_a``, down with ``alpha_b``).
        ``g_min = braking_gain`` (0.8): the braking an actuator 20 % weaker than the model still
        delivers (the applied ``g alpha_b`` stays beyond ``alpha_c`` for ``g >= g_min``);
        ``kappa = braking_fraction`` (0.85) leaves 15 % of it to spare for R errors and the
        discretization. Rule (one-step predictions of the nominal model): the alpha that brings the
        next sigma to 0, i.e. ``alpha_a`` until the curve is near, then on the curve (continuous:
        interpolated between ``alpha_b`` and ``alpha_a``, sigma's change over a step being linear in
        alpha to first order; discrete: the level whose prediction lands nearest it). Bang-bang with
        one switch, the minimum-time structure of the last arc.

        ``across`` (rows, e.g. the targets near 0 or pi): the zone extends over the pole ``P`` (0 or pi)
        next ahead when ``theta*`` lies in the half-turn just beyond it. The curve then has a second
        piece before the pole, where the torque ``-R alpha sin theta`` has the other sign, so the
        braking bound ``alpha_b'`` is the other one of the two bounds: the energy level
        of ``alpha_c' = kappa g_min alpha_b'`` through ``(P, theta_dot_P)``, where ``theta_dot_P`` is
        the first piece's rate at the pole (``J_alpha(P, .)`` does not depend on alpha at 0, and only
        by ``2 alpha R`` at pi, so the pieces join where the rates do). The same one-step rule applies,
        with sigma taken on the piece where the predicted state lies (two switches: accelerate, brake
        up to the pole, brake beyond it, the structure of the DP's approaches to such targets).
        """
        R = self.R
        s = np.sin(target)
        a_star = equilibrium_alpha(target)
        ahead = direction * s > 0.0  # the motion runs toward theta*, with sin theta* of this sign
        alpha_b = np.where(ahead, self.alpha_max, self.alpha_min)
        alpha_a = np.where(ahead, self.alpha_min, self.alpha_max)
        alpha_c = a_star + self.braking_fraction * (self.braking_gain * alpha_b - a_star)
        to_0 = (direction * (0.0 - theta)) % TWO_PI
        to_pi = (direction * (math.pi - theta)) % TWO_PI
        to_pole = np.minimum(to_0, to_pi)
        moving = theta_dot != 0.0
        zone = (to_target < to_pole) & moving
        j_end = energy(target, 0.0 * target, alpha_c, R)
        # the second piece, before the pole ahead (rows in `across` with theta* just beyond it)
        pole_at = np.where(to_0 <= to_pi, 0.0, math.pi)
        alpha_b2 = np.where(ahead, self.alpha_min, self.alpha_max)  # before the pole sin theta has the other sign
        alpha_c2 = self.braking_fraction * self.braking_gain * alpha_b2
        td_pole_sq = 2.0 * (j_end - energy(pole_at, 0.0 * pole_at, alpha_c, R))
        before = np.zeros(theta.shape, dtype=bool) if across is None else across
        before = before & moving & (to_pole < to_target) & (to_target < to_pole + math.pi) & (td_pole_sq > 0.0)
        j_end2 = energy(pole_at, np.sqrt(np.maximum(td_pole_sq, 0.0)), alpha_c2, R)

        def sigma(th1: np.ndarray, td1: np.ndarray, k: tuple = ()) -> np.ndarray:
            """sigma at predicted states, on the piece where each lies (``k``: extra trailing axis)."""
            ix = (slice(None),) + (None,) * len(k)
            sig1 = (energy(th1, td1, alpha_c[ix], R) - j_end[ix]) / R
            sig2 = (energy(th1, td1, alpha_c2[ix], R) - j_end2[ix]) / R
            passed = direction[ix] * wrap_angle(th1 - pole_at[ix]) > 0.0
            return np.where(before[ix] & ~passed, sig2, sig1)

        # before the pole the bounds swap roles; on the first piece they are as in zone 1
        a_brake = np.where(before, alpha_b2, alpha_b)
        a_acc = np.where(before, alpha_b, alpha_a)
        zone = zone | before
        if self.levels is not None:  # the level whose one-step prediction lands nearest the curve
            lv = self.levels[None, :]
            th1, td1 = self.predict_next(theta[:, None], theta_dot[:, None], lv)
            sig1 = sigma(th1, td1, (1,))
            return zone, self.levels[np.abs(sig1).argmin(axis=1)]
        th_b, td_b = self.predict_next(theta, theta_dot, a_brake)
        th_a, td_a = self.predict_next(theta, theta_dot, a_acc)
        sig_b = sigma(th_b, td_b)
        sig_a = sigma(th_a, td_a)
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.clip(-sig_b / (sig_a - sig_b), 0.0, 1.0)
        frac = np.where(sig_b >= 0.0, 0.0, np.where(sig_a <= 0.0, 1.0, frac))
        return zone, a_brake + frac * (a_acc - a_brake)

    def capture_alpha(
        self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(the capture law's alpha, whether the state is in the hold region); batched."""
        alpha, in_hold, _ = self._capture(theta, theta_dot, target)
        return alpha, in_hold

    def _capture(
        self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(the capture law's alpha, in the hold region, on the braking arc short of ``r_arc`` tolerances)."""
        theta = np.asarray(theta, dtype=np.float64)
        theta_dot = np.asarray(theta_dot, dtype=np.float64)
        target = np.asarray(target, dtype=np.float64)
        R = self.R
        v = theta_dot / self.omega0
        s, c = np.sin(target), np.cos(target)
        a_star = equilibrium_alpha(target)
        sin_th = np.sin(theta)

        # -- saddle targets: energy about alpha* --------------------------------
        e = target_energy_error(theta, theta_dot, target, R)
        direction = np.where(v != 0.0, _sign(v), _sign(-sin_th * (2.0 * np.cos(theta) + a_star)))
        to_target = (direction * (target - theta)) % TWO_PI
        to_mirror = (direction * (-target - theta)) % TWO_PI
        good = to_target <= to_mirror
        e_ref = np.where(good, self.approach_energy, self.margin * _sign(e))
        alpha_saddle = self.quantize(
            self.energy_law(theta, v, a_star, e - e_ref, self.brake_saddle, self.e_band, self.vs_band), a_star
        )
        # -- targets near 0 / pi: energy about the centre-making alpha_c --------------
        alpha_c = np.where(c > 0.0, self.alpha_max, self.alpha_min)
        centre = np.where(c > 0.0, 0.0, math.pi)
        delta = np.abs(wrap_angle(target - centre))
        # very close to the centre: settle on the centre itself (d -> delta < tolerance)
        settle = delta < self.centre_fraction * self.config.success_tolerance
        level = np.where(settle, centre, target)
        e_c = (energy(theta, theta_dot, alpha_c, R) - energy(level, 0.0 * level, alpha_c, R)) / R
        alpha_pole = self.quantize(
            self.energy_law(theta, v, alpha_c, e_c, self.brake_pole, self.pole_e_band, self.pole_vs_band), alpha_c
        )
        pole = np.abs(s) < self.s_pole

        # -- the braking arc (saddle targets; near-pole targets that are not settled on the pole) --
        on_arc = np.zeros(theta.shape, dtype=bool)
        arc_rows = ~pole | (self.pole_arc & ~settle)
        if self.braking:
            across = {"none": np.zeros_like(pole), "pole": pole & ~settle, "all": ~settle}[self.arc_across]
            on_arc, alpha_arc = self.braking_arc(theta, theta_dot, target, direction, to_target, across)
            on_arc &= arc_rows
            alpha_saddle = np.where(on_arc, alpha_arc, alpha_saddle)
            alpha_pole = np.where(on_arc, alpha_arc, alpha_pole)

        alpha = np.where(pole, alpha_pole, alpha_saddle)
        d = np.hypot(wrap_angle(theta - target), v)
        # near 0 / pi the control gain -R sin(theta) changes sign across the centre: hold only on theta*'s side
        r_hold = np.where(pole, np.where(settle, 0.0, np.minimum(self.r_hold, 0.5 * delta)), self.r_hold)
        # on the arc the hold takes over at r_arc tolerances, or at its own (smaller) region's edge
        r_arc = np.minimum(self.r_arc * self.config.success_tolerance, np.where(pole, r_hold, np.inf))
        return alpha, d <= r_hold, on_arc & (d > r_arc)


class PaperSwitchingPolicy(Policy):
    """The open-loop manoeuvre of the paper's section 5.4, generalized to any start, target and action set.

    The paper starts rotating at alpha = 3, waits until the state reaches the
    crossing ("point 1") of its alpha = 3 energy curve with the alpha = -1 curve
    through the target (5pi/3, 0), then switches to alpha = -1 once. For two
    charge ratios the curves ``J_1 = theta_dot^2/2 + R sin^2 theta + alpha_1 R (1 - cos theta)``
    and ``J_2 = ... + alpha_2 R (1 - cos theta)`` meet where (eq. 29, generalized)::

        (alpha_1 - alpha_2) R (1 - cos theta_1) = J_1 - J_2
        cos theta_1 = 1 - (J_1 - J_2) / (R (alpha_1 - alpha_2))

    For the paper's alpha_1 = 3, alpha_2 = -1 this is
    ``cos theta_1 = 1 - (J_3 - J_-1) / (4R)``; the printed eq. (30) has
    ``J_3 + J_-1``, a sign error (with the paper's J_3 = 1.20e-5 s^-2 and
    J_-1 = 4.55e-7 s^-2 the correct crossing is theta_1 = 1.30 pi, not 5pi/4).

    Rule, at the first step of an episode (from the observed state):

    * alpha_2 = alpha* = -2 cos theta* (continuous), or the level nearest alpha*
      (discrete; alpha* is generally not a level, then (theta*, 0) is not an
      equilibrium of alpha_2: the manoeuvre can at best pass through the
      target, which is the honest open-loop outcome). J_2 = energy of (theta*, 0) at alpha_2.
    * candidates alpha_1: the levels (discrete) or 7 evenly spaced values on
      [-alpha_max, alpha_max] (continuous), except alpha_2. For each, both roots
      theta_1 of the formula above, with the rate sign that flows into theta*
      along alpha_2's curve (toward theta* without passing its mirror -theta*).
    * the nominal model (the core's rk4_step) gives the control step at which
      the alpha_1 trajectory passes each crossing; the candidate passing
      soonest (within the episode's 400 steps) is chosen, and the switch is
      scheduled for the control step nearest the crossing.

    Then open loop: alpha_1 until the scheduled step, alpha_2 from then on, no
    feedback. If no candidate crosses, alpha_2 throughout. With a 30 s control
    period the switch lands up to half a period off the crossing, which puts
    the state on a neighbouring energy level, and the target is a saddle: the
    manoeuvre is fragile by design (kept faithful for the benchmark).

    Memory (``state``, 4 columns per env: alpha_1, switch step, steps taken,
    alpha_2): pass it back with ``episode_start``; ``state=None`` plans afresh
    from the current observation, so a caller that drops the state gets a
    re-planning (closed-loop-timed) variant instead.
    """

    name = "paper-switching"
    memory_size = 4
    max_steps = 400

    def __init__(self, config: EnvConfig) -> None:
        super().__init__(config)
        if self.levels is None:
            self.candidates = np.linspace(-config.alpha_max, config.alpha_max, 7)
        else:
            self.candidates = np.sort(self.levels)

    def target_alpha(self, target: np.ndarray) -> np.ndarray:
        """alpha_2: alpha* (continuous) or the level nearest alpha* (discrete)."""
        return self.nearest_level(equilibrium_alpha(target))

    @staticmethod
    def crossing_cos(J1: np.ndarray, J2: np.ndarray, alpha1: np.ndarray, alpha2: np.ndarray, R: float) -> np.ndarray:
        """cos theta_1 where the alpha_1 curve of energy J_1 meets the alpha_2 curve of energy J_2 (J in s^-2)."""
        return 1.0 - (J1 - J2) / (R * (alpha1 - alpha2))

    def plan(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Memory rows (alpha_1, switch step, 0, alpha_2) for starts (rad, rad/s) and targets (rad)."""
        R = self.R
        n = theta.shape[0]
        a2 = self.target_alpha(target)
        J2 = energy(target, 0.0 * target, a2, R)
        cand = np.broadcast_to(self.candidates, (n, self.candidates.size))
        J1 = energy(theta[:, None], theta_dot[:, None], cand, R)
        same = np.abs(cand - a2[:, None]) < 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            cos1 = self.crossing_cos(J1, J2[:, None], cand, a2[:, None], R)
        valid = (~same) & (np.abs(cos1) <= 1.0)
        base = np.arccos(np.clip(cos1, -1.0, 1.0))
        roots = np.stack([base, TWO_PI - base], axis=-1)  # (n, C, 2)
        tg = target[:, None, None]
        direction = np.where((tg - roots) % TWO_PI <= (-tg - roots) % TWO_PI, 1.0, -1.0)
        # passage times along the alpha_1 trajectories (nominal model, control steps)
        th, td = np.repeat(theta[:, None], cand.shape[1], 1), np.repeat(theta_dot[:, None], cand.shape[1], 1)
        best_step = np.full((n, cand.shape[1], 2), np.inf)
        prev_err = wrap_angle(th[..., None] - roots) * direction
        for k in range(self.max_steps):
            th, td = self.predict_next(th, td, cand)
            err = wrap_angle(th[..., None] - roots) * direction
            moving = np.sign(td)[..., None] == direction
            crossed = (prev_err < 0.0) & (err >= 0.0) & (np.abs(err - prev_err) < math.pi) & moving
            step = np.where(-prev_err <= err, k, k + 1)  # the control step nearest the crossing
            best_step = np.where(crossed & np.isinf(best_step), step, best_step)
            prev_err = err
            found = np.where(valid[..., None], best_step, np.inf).min(axis=(1, 2))
            if np.all(found <= k - 1):
                break  # every row has its earliest crossing (later ones land on later steps)
        best_step = np.where(valid[..., None], best_step, np.inf)
        flat = best_step.reshape(n, -1)
        j = flat.argmin(axis=1)
        k_switch = flat[np.arange(n), j]
        a1 = cand[np.arange(n), j // 2]
        feasible = np.isfinite(k_switch)
        return np.stack([np.where(feasible, a1, a2), np.where(feasible, k_switch, 0.0), np.zeros(n), a2], axis=1)

    def _alpha(self, theta, theta_dot, target, obs, memory):
        fresh = np.isnan(memory[:, 0])
        if fresh.any():
            memory[fresh] = self.plan(theta[fresh], theta_dot[fresh], target[fresh])
        alpha = np.where(memory[:, 2] < memory[:, 1], memory[:, 0], memory[:, 3])
        memory[:, 2] += 1.0
        return alpha, memory
