"""The 3-D plant of ``LorentzDumbbell3D-v0``: a rigid charged dumbbell in exact gravity and a tilted dipole.

Only the dynamics are new; the task (energy error, distance, tumbling, reward, observation with
its noise, info quantities) is v0's :func:`lorentz_gym.task.outcome`, applied to the in-plane
projection of the rod. Pure Python floats (``math`` only): no scipy, no numpy in the step.

Frame (inertial, SI): x toward the satellite at t = 0 (the reset), y along its velocity, z the
orbit normal = the Earth's rotation axis. The centre of mass starts on the circular prograde
equatorial orbit of radius ``params.r0`` (speed sqrt(mu / r0)).

The field: a dipole tilted by ``psi`` (``dipole_tilt``, deg) from z that rotates with the Earth
at ``params.omega_earth``. At t = 0 the meridian of the geomagnetic north pole lies at the angle
``L`` (``dipole_longitude``, rad) from x toward y, so the physical dipole moment points along
``-(sin psi cos L, sin psi sin L, cos psi)``::

    n(t) = (sin psi cos(L + w_E t), sin psi sin(L + w_E t), cos psi)
    B(r) = (B0 / |r|^3) (3 (n . r_hat) r_hat - n)          B0 < 0 (params.B0, Wb m)

At psi = 0 it is the planar model's field, ``-(B0 / r^3) z`` in the equatorial plane.

The body: end masses m = ``params.end_mass`` at ``r_A = r + a u``, ``r_B = r - a u`` (u the unit
vector toward end A, a = ``params.a``), angular velocity w (perpendicular to u). On each end,
per unit end mass, gravity ``-mu r_i / |r_i|^3`` and the Lorentz force
``(q_i / m) (v_i - w_E z x r_i) x B(r_i)`` with ``q_A = -q_B``; end A carries
``q_A / m = -params.alpha_to_q_over_m(alpha)`` (v0's mapping: alpha = 1 is |q/m| = 3.15e-5 C/kg at
the default params), while the force uses the physical velocity relative to the field. Newton-Euler::

    r'' = (f_A + f_B) / 2,     w' = R_scale u x (f_A - f_B) / (2 a),     u' = w x u

(``R_scale`` scales the torque, as it scales R in v0). The state (r, v, u, w) is integrated by
``substeps`` classic RK4 steps per control step of ``dt`` seconds, alpha held; u is renormalized
after each step.

Outputs, in the osculating orbit frame (e_r = r / |r|, e_n along r x v, e_t = e_n x e_r):
theta = atan2(u . e_t, u . e_r) (the angle of the rod's projection on the orbit plane from the
local vertical), theta' its rate relative to the rotating local vertical, the out-of-plane angle
beta = asin(u . e_n) (signed; |beta| is the angle between the rod and the orbit plane) and beta'.

Accuracy against the DOP853 truth model (``agents.truth_spatial``, rtol = atol = 1e-12), measured
by ``python benchmarks/sim_to_real.py --accuracy-only`` (the table is also in
``benchmarks/results/sim-to-real.md``): at the default ``dt = 30 s``, ``substeps = 4`` (7.5 s RK4
steps), over one orbit (190 steps) from the paper's start (pi, 0.0015 rad/s) at alpha = 3 and
psi = 9.5 deg, where the rod leaves the plane by 57 deg: max |theta error| 2.4e-7 rad, max |beta
error| 9.7e-8 rad, max |theta' error| 5.5e-7 omega0 (11.5 deg: 2.2e-7, 9.4e-8, 6.2e-7); with
``substeps = 8`` about 16 times less (fourth order). At zero tilt the env stays within 1.1e-9 rad of
``LorentzPendulum-v0`` with ``SatelliteParams.physical()`` after 100 steps, and beta stays 0.
Gravity only, the attitude's Jacobi integral drifts by 4.5e-9 R over 400 steps (tests/test_spatial.py).

The projection is singular where the rod points along the orbit normal (|beta| -> 90 deg): there
theta' grows without bound, so such an episode ends as v0's tumble (``|theta'| > max_rate omega0``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple

from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import SCALAR, TWO_PI
from lorentz_gym.task import StepConsts, StepResult, TaskState, initial_state, outcome, reset_result
from lorentz_gym.validate import finite_real

__all__ = [
    "DEFAULT_DIPOLE_TILT",
    "DEFAULT_OUT_OF_PLANE_BOUND",
    "SPATIAL_KWARGS",
    "SPATIAL_RESET_OPTION_KEYS",
    "BodyState",
    "SpatialConfig",
    "SpatialConsts",
    "SpatialState",
    "SpatialStepResult",
    "advance_spatial",
    "body_initial_state",
    "check_spatial_reset_options",
    "dipole_axis",
    "dipole_field",
    "invariants",
    "project",
    "spatial_initial_state",
    "spatial_reset_result",
    "spatial_rhs",
    "spatial_transition",
]

#: Default tilt of the dipole from the rotation axis, deg (IGRF, about 9.5 deg).
DEFAULT_DIPOLE_TILT = 9.5
#: Default bound on |out_of_plane| for success, deg.
DEFAULT_OUT_OF_PLANE_BOUND = 10.0
#: The keyword arguments the 3-D env adds to v0's.
SPATIAL_KWARGS = ("dipole_tilt", "out_of_plane_bound")
#: ``reset(options=...)`` keys: v0's and the out-of-plane state and the dipole's longitude.
SPATIAL_RESET_OPTION_KEYS = ("theta", "theta_dot", "target", "out_of_plane", "out_of_plane_rate", "dipole_longitude")
_OPTION_UNITS = {
    "theta": "rad",
    "theta_dot": "rad/s",
    "target": "rad",
    "out_of_plane": "rad",
    "out_of_plane_rate": "rad/s",
    "dipole_longitude": "rad",
}

#: (x, y, z, vx, vy, vz, ux, uy, uz, wx, wy, wz): position (m), velocity (m/s) of the centre of mass,
#: unit vector toward end A, angular velocity (rad/s), inertial frame
BodyState = tuple[float, float, float, float, float, float, float, float, float, float, float, float]


@dataclass(frozen=True)
class SpatialConfig:
    """The settings of ``LorentzDumbbell3D-v0``: v0's (:class:`EnvConfig`) plus the dipole's tilt and the bound.

    Attributes:
        env: v0's settings (``params``, ``dt``, ``substeps``, reward, success tolerance, ...).
        dipole_tilt: psi, deg, in [0, 90].
        out_of_plane_bound: success needs |out_of_plane| <= this, deg, in (0, 90].
    """

    env: EnvConfig = field(default_factory=EnvConfig)
    dipole_tilt: float = DEFAULT_DIPOLE_TILT
    out_of_plane_bound: float = DEFAULT_OUT_OF_PLANE_BOUND

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "dipole_tilt", finite_real("dipole_tilt", self.dipole_tilt, low=0.0, high=90.0, unit="deg")
        )
        bound = finite_real(
            "out_of_plane_bound", self.out_of_plane_bound, low=0.0, high=90.0, low_open=True, unit="deg"
        )
        object.__setattr__(self, "out_of_plane_bound", bound)
        lag = getattr(self.env, "charge_time_constant", 0.0)  # a charge lag, where v0's settings have one
        if lag != 0.0:
            raise ValueError(
                "charge_time_constant must be 0 (allowed: 0 s) in LorentzDumbbell3D-v0: its dynamics apply "
                f"alpha at once; got {lag!r} s"
            )

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> SpatialConfig:
        """Validate the env's keyword arguments (v0's and :data:`SPATIAL_KWARGS`)."""
        own = {k: kwargs.pop(k) for k in SPATIAL_KWARGS if k in kwargs}
        return cls(env=EnvConfig.from_kwargs(**kwargs), **own)

    def consts(self) -> SpatialConsts:
        """The constants :func:`spatial_transition` reads."""
        p = self.env.params
        psi = math.radians(self.dipole_tilt)
        return SpatialConsts(
            step=self.env.step_consts(),
            mu=p.mu,
            r0=p.r0,
            a=p.a,
            b0=p.B0,
            omega_earth=p.omega_earth,
            qm_a_per_alpha=-float(p.alpha_to_q_over_m(1.0)),
            sin_tilt=math.sin(psi),
            cos_tilt=math.cos(psi),
            torque_scale=self.env.R_scale,
            out_of_plane_bound=math.radians(self.out_of_plane_bound),
        )

    def to_kwargs(self) -> dict[str, Any]:
        """Plain-Python keyword arguments that rebuild this configuration."""
        return {**self.env.to_kwargs(), **{f.name: getattr(self, f.name) for f in fields(self) if f.name != "env"}}


class SpatialConsts(NamedTuple):
    """The constants of a 3-D step, from :meth:`SpatialConfig.consts` (SI units)."""

    step: StepConsts  #: v0's step constants (nominal R, dt, substeps, reward, success tolerance, ...)
    mu: float  #: m^3/s^2
    r0: float  #: radius of the initial circular orbit, m
    a: float  #: half rod length, m
    b0: float  #: dipole strength, Wb m (< 0)
    omega_earth: float  #: rotation rate of the field, rad/s
    qm_a_per_alpha: float  #: q_A / m of end A per unit alpha, C/kg
    sin_tilt: float  #: sin psi
    cos_tilt: float  #: cos psi
    torque_scale: float  #: R_scale: the plant's torques are scaled by it
    out_of_plane_bound: float  #: success bound on |beta|, rad


class SpatialState(NamedTuple):
    """One env's state: v0's :class:`TaskState` of the in-plane projection plus the 3-D body."""

    task: TaskState  #: theta (rad, [0, 2pi]), theta_dot (rad/s), target (rad), energy error
    body: BodyState  #: the rigid body, inertial SI
    time: float  #: s since the reset (the dipole has turned by omega_earth * time)
    dipole_longitude: float  #: L at t = 0, rad
    out_of_plane: float  #: beta, rad
    out_of_plane_rate: float  #: beta', rad/s


class SpatialStepResult(NamedTuple):
    """What one 3-D step gives: v0's :class:`StepResult` of the projection and the out-of-plane motion."""

    state: SpatialState  #: the state after the step
    task: StepResult  #: reward, terminated, distance, is_success (in-plane: d <= tol), obs, ...
    in_bounds: bool  #: |out_of_plane| <= out_of_plane_bound
    is_success: bool  #: the task's is_success and in_bounds


# -- the field -------------------------------------------------------------------------------------
def dipole_axis(t: float, sin_tilt: float, cos_tilt: float, longitude: float, omega_earth: float) -> tuple:
    """Unit geomagnetic north axis n at time ``t`` (s): (sin psi cos(L + w_E t), sin psi sin(L + w_E t), cos psi)."""
    lon = longitude + omega_earth * t
    return sin_tilt * math.cos(lon), sin_tilt * math.sin(lon), cos_tilt


def dipole_field(x: float, y: float, z: float, axis: tuple, b0: float) -> tuple[float, float, float]:
    """The dipole field (T) at (x, y, z) (m): (B0 / |r|^3) (3 (n . r_hat) r_hat - n), ``b0`` in Wb m."""
    nx, ny, nz = axis
    r2 = x * x + y * y + z * z
    k = b0 / (r2 * math.sqrt(r2))
    s = 3.0 * (nx * x + ny * y + nz * z) / r2
    return k * (s * x - nx), k * (s * y - ny), k * (s * z - nz)


# -- the right-hand side -----------------------------------------------------------------------------
def spatial_rhs(t: float, s: BodyState, qm_a: float, c: SpatialConsts, longitude: float) -> BodyState:
    """d/dt of the body state at time ``t`` (s) with end A's specific charge ``qm_a`` (C/kg)."""
    x, y, z, vx, vy, vz, ux, uy, uz, wx, wy, wz = s
    a, mu = c.a, c.mu
    k = 1.0 / math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux * k, uy * k, uz * k
    # gravity: 1/|r_A|^3 + 1/|r_B|^3 and their difference without cancellation
    d2 = x * x + y * y + z * z
    ru = x * ux + y * uy + z * uz
    a2 = a * a
    ra2 = d2 + 2.0 * a * ru + a2
    rb2 = d2 - 2.0 * a * ru + a2
    ra, rb = math.sqrt(ra2), math.sqrt(rb2)
    ia3, ib3 = 1.0 / (ra2 * ra), 1.0 / (rb2 * rb)
    gsum = ia3 + ib3
    # rB^3 - rA^3 = (rB - rA)(rA^2 + rA rB + rB^2), rB - rA = -4 a (r.u) / (rA + rB)
    gdif = (-4.0 * a * ru / (ra + rb)) * (ra2 + ra * rb + rb2) * ia3 * ib3  # 1/rA^3 - 1/rB^3
    # per unit end mass: f_A + f_B = -mu (r gsum + a u gdif), f_A - f_B = -mu (r gdif + a u gsum)
    ax = -0.5 * mu * (x * gsum + a * ux * gdif)
    ay = -0.5 * mu * (y * gsum + a * uy * gdif)
    az = -0.5 * mu * (z * gsum + a * uz * gdif)
    fx, fy, fz = -mu * x * gdif, -mu * y * gdif, -mu * z * gdif  # the u-part of f_A - f_B has no torque
    # u' = w x u
    dux, duy, duz = wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux
    if qm_a != 0.0:
        axis = dipole_axis(t, c.sin_tilt, c.cos_tilt, longitude, c.omega_earth)
        we = c.omega_earth
        px, py, pz = a * ux, a * uy, a * uz
        ex, ey, ez = a * dux, a * duy, a * duz  # velocity of end A relative to the centre of mass
        # end A at r + p with velocity v + e; end B at r - p with v - e; relative to the field: v_i - w_E z x r_i
        xa, ya, za = x + px, y + py, z + pz
        xb, yb, zb = x - px, y - py, z - pz
        gax, gay, gaz = vx + ex + we * ya, vy + ey - we * xa, vz + ez
        gbx, gby, gbz = vx - ex + we * yb, vy - ey - we * xb, vz - ez
        bax, bay, baz = dipole_field(xa, ya, za, axis, c.b0)
        bbx, bby, bbz = dipole_field(xb, yb, zb, axis, c.b0)
        lax, lay, laz = gay * baz - gaz * bay, gaz * bax - gax * baz, gax * bay - gay * bax
        lbx, lby, lbz = gby * bbz - gbz * bby, gbz * bbx - gbx * bbz, gbx * bby - gby * bbx
        # f_LA = qm_a (g_A x B_A), f_LB = -qm_a (g_B x B_B)
        ax += 0.5 * qm_a * (lax - lbx)
        ay += 0.5 * qm_a * (lay - lby)
        az += 0.5 * qm_a * (laz - lbz)
        fx += qm_a * (lax + lbx)
        fy += qm_a * (lay + lby)
        fz += qm_a * (laz + lbz)
    kw = c.torque_scale / (2.0 * a)
    return (
        vx,
        vy,
        vz,
        ax,
        ay,
        az,
        dux,
        duy,
        duz,
        kw * (uy * fz - uz * fy),
        kw * (uz * fx - ux * fz),
        kw * (ux * fy - uy * fx),
    )


def _axpy(s: BodyState, h: float, d: BodyState) -> BodyState:
    return tuple(si + h * di for si, di in zip(s, d, strict=True))  # type: ignore[return-value]


def advance_spatial(
    body: BodyState, time: float, alpha: float, longitude: float, c: SpatialConsts
) -> tuple[BodyState, float]:
    """Hold ``alpha`` for ``c.step.dt`` s: ``c.step.substeps`` classic RK4 steps; returns (body, time) after.

    u is renormalized (and w made perpendicular to it) after the step.
    """
    qm = c.qm_a_per_alpha * alpha
    n = c.step.substeps
    h = c.step.dt / n
    half = 0.5 * h
    s = body
    t = time
    for i in range(n):
        k1 = spatial_rhs(t, s, qm, c, longitude)
        k2 = spatial_rhs(t + half, _axpy(s, half, k1), qm, c, longitude)
        k3 = spatial_rhs(t + half, _axpy(s, half, k2), qm, c, longitude)
        k4 = spatial_rhs(t + h, _axpy(s, h, k3), qm, c, longitude)
        h6 = h / 6.0
        s = tuple(
            si + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4) for si, a1, a2, a3, a4 in zip(s, k1, k2, k3, k4, strict=True)
        )  # type: ignore[assignment]
        t = time + (i + 1) * h
    x, y, z, vx, vy, vz, ux, uy, uz, wx, wy, wz = s
    k = 1.0 / math.sqrt(ux * ux + uy * uy + uz * uz)
    ux, uy, uz = ux * k, uy * k, uz * k
    wu = wx * ux + wy * uy + wz * uz
    return (x, y, z, vx, vy, vz, ux, uy, uz, wx - wu * ux, wy - wu * uy, wz - wu * uz), time + c.step.dt


# -- projection on the orbit plane -------------------------------------------------------------------
def project(
    body: BodyState, time: float, alpha: float, longitude: float, c: SpatialConsts
) -> tuple[float, float, float, float]:
    """(theta rad in (-pi, pi], theta' rad/s, beta rad, beta' rad/s) of the body in the osculating orbit frame.

    theta' is relative to the rotating local vertical; the frame's rotation is taken from the
    right-hand side at ``alpha`` (the charge ratio applied just before).
    """
    d = spatial_rhs(time, body, c.qm_a_per_alpha * alpha, c, longitude)
    x, y, z, vx, vy, vz, ux, uy, uz = body[:9]
    ax, ay, az, dux, duy, duz = d[3:9]
    rn = math.sqrt(x * x + y * y + z * z)
    erx, ery, erz = x / rn, y / rn, z / rn
    vr = vx * erx + vy * ery + vz * erz
    derx, dery, derz = (vx - vr * erx) / rn, (vy - vr * ery) / rn, (vz - vr * erz) / rn
    hx, hy, hz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    hn = math.sqrt(hx * hx + hy * hy + hz * hz)
    enx, eny, enz = hx / hn, hy / hn, hz / hn
    dhx, dhy, dhz = y * az - z * ay, z * ax - x * az, x * ay - y * ax  # d(r x v)/dt = r x a
    dh_n = dhx * enx + dhy * eny + dhz * enz
    denx, deny, denz = (dhx - dh_n * enx) / hn, (dhy - dh_n * eny) / hn, (dhz - dh_n * enz) / hn
    etx, ety, etz = eny * erz - enz * ery, enz * erx - enx * erz, enx * ery - eny * erx
    # d e_t = d e_n x e_r + e_n x d e_r
    detx = deny * erz - denz * ery + eny * derz - enz * dery
    dety = denz * erx - denx * erz + enz * derx - enx * derz
    detz = denx * ery - deny * erx + enx * dery - eny * derx
    ur = ux * erx + uy * ery + uz * erz
    ut = ux * etx + uy * ety + uz * etz
    un = ux * enx + uy * eny + uz * enz
    dur = dux * erx + duy * ery + duz * erz + ux * derx + uy * dery + uz * derz
    dut = dux * etx + duy * ety + duz * etz + ux * detx + uy * dety + uz * detz
    dun = dux * enx + duy * eny + duz * enz + ux * denx + uy * deny + uz * denz
    q2 = ur * ur + ut * ut
    if q2 < 1e-30:  # the rod along the orbit normal: the projection has no angle; report a tumble-sized rate
        return math.atan2(ut, ur), math.copysign(math.inf, 1.0), math.copysign(0.5 * math.pi, un), 0.0
    beta = math.asin(max(-1.0, min(1.0, un)))
    return math.atan2(ut, ur), (ur * dut - ut * dur) / q2, beta, dun / math.sqrt(q2)


# -- states ----------------------------------------------------------------------------------------
def body_initial_state(
    theta: float, theta_dot: float, out_of_plane: float, out_of_plane_rate: float, c: SpatialConsts
) -> BodyState:
    """The body at t = 0: centre of mass at (r0, 0, 0) with the circular velocity (0, sqrt(mu / r0), 0).

    The rod's in-plane angle ``theta`` (rad) and its rate ``theta_dot`` (rad/s, relative to the
    rotating local vertical), out-of-plane angle ``out_of_plane`` (rad, |.| < pi/2) and its rate (rad/s).
    """
    r0 = c.r0
    v = math.sqrt(c.mu / r0)
    n = v / r0
    cb, sb, ct, st = math.cos(out_of_plane), math.sin(out_of_plane), math.cos(theta), math.sin(theta)
    ux, uy, uz = cb * ct, cb * st, sb
    rate = theta_dot + n
    dux = -out_of_plane_rate * sb * ct - cb * rate * st
    duy = -out_of_plane_rate * sb * st + cb * rate * ct
    duz = out_of_plane_rate * cb
    # w = u x u' (perpendicular to u)
    wx, wy, wz = uy * duz - uz * duy, uz * dux - ux * duz, ux * duy - uy * dux
    return (r0, 0.0, 0.0, 0.0, v, 0.0, ux, uy, uz, wx, wy, wz)


def spatial_initial_state(
    theta: float,
    theta_dot: float,
    target: float,
    out_of_plane: float,
    out_of_plane_rate: float,
    dipole_longitude: float,
    c: SpatialConsts,
) -> SpatialState:
    """The :class:`SpatialState` of a reset (time 0); the task state is v0's :func:`~lorentz_gym.task.initial_state`."""
    task = initial_state(theta, theta_dot, target, c.step, SCALAR)
    body = body_initial_state(task.theta, theta_dot, out_of_plane, out_of_plane_rate, c)
    return SpatialState(task, body, 0.0, dipole_longitude % TWO_PI, out_of_plane, out_of_plane_rate)


def check_spatial_reset_options(options: Mapping[str, Any] | None) -> dict[str, float]:
    """Validate reset ``options`` (:data:`SPATIAL_RESET_OPTION_KEYS`): finite, ``out_of_plane`` in (-pi/2, pi/2)."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict with keys from {SPATIAL_RESET_OPTION_KEYS}, got {options!r}")
    unknown = set(options) - set(SPATIAL_RESET_OPTION_KEYS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {list(SPATIAL_RESET_OPTION_KEYS)}")
    out = {}
    for key, value in options.items():
        if key == "out_of_plane":
            out[key] = finite_real(
                "reset option 'out_of_plane'", value, low=-0.5 * math.pi, high=0.5 * math.pi, low_open=True,
                high_open=True, unit="rad",
            )  # fmt: skip
        else:
            out[key] = finite_real(f"reset option {key!r}", value, unit=_OPTION_UNITS[key])
    return out


# -- the transition ----------------------------------------------------------------------------------
def _with_bounds(state: SpatialState, res: StepResult, c: SpatialConsts) -> SpatialStepResult:
    ok = abs(state.out_of_plane) <= c.out_of_plane_bound
    return SpatialStepResult(state, res, ok, bool(res.is_success) and ok)


def spatial_transition(
    state: SpatialState, alpha: float, c: SpatialConsts, noise_theta: float = 0.0, noise_rate: float = 0.0
) -> SpatialStepResult:
    """THE 3-D step: :func:`advance_spatial` then :func:`project`, then v0's :func:`lorentz_gym.task.outcome`.

    ``alpha`` is the applied charge ratio (after the actuator gain), held for ``c.step.dt`` s.
    """
    body, time = advance_spatial(state.body, state.time, alpha, state.dipole_longitude, c)
    theta, theta_dot, beta, beta_dot = project(body, time, alpha, state.dipole_longitude, c)
    theta = SCALAR.mod_two_pi(theta)
    res = outcome(state.task, alpha, theta, theta_dot, c.step, SCALAR, noise_theta, noise_rate)
    new = SpatialState(res.state, body, time, state.dipole_longitude, beta, beta_dot)
    return _with_bounds(new, res, c)


def spatial_reset_result(
    state: SpatialState, c: SpatialConsts, noise_theta: float = 0.0, noise_rate: float = 0.0
) -> SpatialStepResult:
    """The outputs of a freshly reset ``state`` (v0's :func:`~lorentz_gym.task.reset_result` of the projection)."""
    return _with_bounds(state, reset_result(state.task, c.step, SCALAR, noise_theta, noise_rate), c)


# -- invariants ----------------------------------------------------------------------------------------
def invariants(body: BodyState, c: SpatialConsts) -> tuple[float, tuple[float, float, float]]:
    """Energy (J/kg) and angular momentum (m^2/s, inertial) of the body per unit end mass; conserved at zero charge.

    Energy ``|v|^2 + a^2 |w|^2 - mu / |r_A| - mu / |r_B|``; angular momentum ``2 r x v + 2 a^2 w``
    (w perpendicular to u).
    """
    x, y, z, vx, vy, vz, ux, uy, uz, wx, wy, wz = body
    a = c.a
    ra = math.sqrt((x + a * ux) ** 2 + (y + a * uy) ** 2 + (z + a * uz) ** 2)
    rb = math.sqrt((x - a * ux) ** 2 + (y - a * uy) ** 2 + (z - a * uz) ** 2)
    energy = vx * vx + vy * vy + vz * vz + a * a * (wx * wx + wy * wy + wz * wz) - c.mu / ra - c.mu / rb
    k = 2.0 * a * a
    ang = (
        2.0 * (y * vz - z * vy) + k * wx,
        2.0 * (z * vx - x * vz) + k * wy,
        2.0 * (x * vy - y * vx) + k * wz,
    )
    return energy, ang
