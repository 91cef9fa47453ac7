"""Optional numba backend: the core's own functions, compiled.

Nothing here is a second copy of the physics or the task. The vector kernel
calls :func:`lorentz_gym.physics.rk4_step_sincos` (the one RK4 formula),
:func:`~lorentz_gym.physics.energy`, :func:`~lorentz_gym.physics.distance`,
:func:`lorentz_gym.task.observation_components`,
:func:`~lorentz_gym.task.target_energy_error` and
:func:`~lorentz_gym.task.reward`, which numba compiles as they are
(``register_jitable``), with a namespace of compiled scalar functions as their
``xp`` argument. The kernel only adds the loops over the envs.

Why it is fast:

* RK4 stage trigonometry: sin and cos of theta once per env-step; the stage
  angles' sin/cos by angle addition with Taylor polynomials of the small offsets
  ``h * theta_dot`` (:func:`~lorentz_gym.physics.sincos_shift`). The vector env
  uses the direct stage evaluation instead whenever an offset could exceed
  :data:`~lorentz_gym.physics.TAYLOR_MAX_OFFSET` (e.g. long ``dt / substeps``).
* Vectorization: ``xp``'s sin, cos, tanh and log1p are branch-free polynomials
  (:func:`fast_sin`, ...; within a few ulp of libm) and ``% 2pi`` is done without
  fmod in the range the vector env checks (:func:`mod_two_pi_near`), so the
  loops over the envs have no calls and LLVM compiles them to AVX2/AVX-512 code
  (LLVM's unroll/inline/alias-check thresholds are raised for that).

Install with ``pip install lorentz-gym[fast]``. Without numba, :data:`AVAILABLE`
is False and the envs use the numpy/pure-Python paths (same results to ~1e-15).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from collections import namedtuple
from typing import Any

import numpy as np

from lorentz_gym import physics, task
from lorentz_gym.physics import SCALAR

__all__ = [
    "AVAILABLE",
    "FAST_TRIG_MAX",
    "WEIGHTS_FIELDS",
    "backend_name",
    "fast_cos",
    "fast_log1p",
    "fast_sin",
    "fast_tanh",
    "rk4_batch_kernel",
    "SINGLE_OBS_SLICE",
    "single_step_kernel",
    "single_step_params",
    "vector_step_kernel",
    "weights_tuple",
]

#: True when numba is importable (the ``fast`` extra). numba itself is imported
#: only when a kernel is first compiled.
AVAILABLE = importlib.util.find_spec("numba") is not None

#: The fields of :class:`~lorentz_gym.task.RewardWeights`, in order.
WEIGHTS_FIELDS = tuple(f.name for f in dataclasses.fields(task.RewardWeights))
#: A numba-friendly stand-in for RewardWeights (same attribute names).
Weights = namedtuple("Weights", WEIGHTS_FIELDS)

# -- vectorizable elementary functions -------------------------------------------
# Branch-free, call-free float64 sin, cos and tanh, so that LLVM can vectorize the
# per-env loop (numba has no vector math library here; libm's sin costs ~8-14 ns).
# Accuracy: within 2 ulp of libm for |x| <= FAST_TRIG_MAX (tests check it). They are
# plain Python functions too (slow, but testable without numba).

#: Largest |x| (rad) for which :func:`fast_sin` / :func:`fast_cos` are used.
FAST_TRIG_MAX = 1.0e5

_TWO_OVER_PI = 0.6366197723675814
# pi/2 in three parts of 33 bits (fdlibm's pio2_1, pio2_2, pio2_2t): k * part is exact for |k| < 2^20
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624879595063154e-21
# Taylor coefficients of sin(r) / r - 1 and cos(r) - 1 in r^2, |r| <= pi/4 (error < 1e-16 * r)
_S = (
    -0.16666666666666666,
    0.008333333333333333,
    -0.0001984126984126984,
    2.7557319223985893e-06,
    -2.505210838544172e-08,
    1.6059043836821613e-10,
    -7.647163731819816e-13,
    2.8114572543455206e-15,
)
_C = (
    -0.5,
    0.041666666666666664,
    -0.001388888888888889,
    2.48015873015873e-05,
    -2.755731922398589e-07,
    2.08767569878681e-09,
    -1.1470745597729725e-11,
    4.779477332387385e-14,
    -1.5619206968586225e-16,
)
_S3, _S5, _S7, _S9, _S11, _S13, _S15, _S17 = _S
_C2, _C4, _C6, _C8, _C10, _C12, _C14, _C16, _C18 = _C
_LN2_HI = 6.93147180369123816490e-01  # 32 bits: k * _LN2_HI is exact for k < 2^20
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.4426950408889634
# 1/n! for the Taylor series of exp(r) - 1, |r| <= ln2 / 2 (error < 5e-18)
_E2, _E3, _E4, _E5, _E6, _E7 = 0.5, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0, 1.0 / 720.0, 1.0 / 5040.0
_E8, _E9, _E10, _E11, _E12, _E13 = (
    1.0 / 40320.0,
    1.0 / 362880.0,
    1.0 / 3628800.0,
    1.0 / 39916800.0,
    1.0 / 479001600.0,
    1.0 / 6227020800.0,
)


def _reduce(x: float) -> tuple[float, float, int]:
    """(sin r, cos r, quadrant) with x = q pi/2 + r, |r| <= pi/4 (+ rounding)."""
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    kf = float(k)
    r = ((x - kf * _PIO2_1) - kf * _PIO2_2) - kf * _PIO2_3
    r2 = r * r
    sr = r + r * r2 * (_S3 + r2 * (_S5 + r2 * (_S7 + r2 * (_S9 + r2 * (_S11 + r2 * (_S13 + r2 * (_S15 + r2 * _S17)))))))
    cr = 1.0 + r2 * (
        _C2 + r2 * (_C4 + r2 * (_C6 + r2 * (_C8 + r2 * (_C10 + r2 * (_C12 + r2 * (_C14 + r2 * (_C16 + r2 * _C18)))))))
    )
    return sr, cr, k & 3


def fast_sin(x: float) -> float:
    """sin(x) for |x| <= FAST_TRIG_MAX (rad), branch-free polynomial (see module notes)."""
    sr, cr, q = _reduce(x)
    v = cr if q & 1 else sr
    return -v if q & 2 else v


def fast_cos(x: float) -> float:
    """cos(x) for |x| <= FAST_TRIG_MAX (rad), branch-free polynomial (see module notes)."""
    sr, cr, q = _reduce(x)
    v = sr if q & 1 else cr
    return -v if (q + 1) & 2 else v


def fast_tanh(x: float) -> float:
    """tanh(x) for any finite x, from exp(2|x|) by range reduction and an exact 2^k (abs error < 3e-16)."""
    a = abs(x)
    y = min(2.0 * a, 40.0)  # tanh(20) == 1.0 in float64
    k = math.floor(y * _INV_LN2 + 0.5)
    kf = float(k)
    r = (y - kf * _LN2_HI) - kf * _LN2_LO
    q = _E11 + r * (_E12 + r * _E13)
    q = _E7 + r * (_E8 + r * (_E9 + r * (_E10 + r * q)))
    q = _E3 + r * (_E4 + r * (_E5 + r * (_E6 + r * q)))
    em1 = r * (1.0 + r * (_E2 + r * q))  # exp(r) - 1
    # 2^k, 0 <= k <= 58, exactly, from the bits of k
    p = 2.0 if k & 1 else 1.0
    p *= 4.0 if k & 2 else 1.0
    p *= 16.0 if k & 4 else 1.0
    p *= 256.0 if k & 8 else 1.0
    p *= 65536.0 if k & 16 else 1.0
    p *= 4294967296.0 if k & 32 else 1.0
    big_m1 = p * em1 + (p - 1.0)  # exp(y) - 1
    t = big_m1 / (big_m1 + 2.0)
    return -t if x < 0.0 else t


_SQRT2 = 1.4142135623730951
# 1 / (2n + 1) for log(m) = 2 atanh(s) = 2 (s + s^3/3 + ...), |s| <= 0.1716 (error < 1e-19)
_L = tuple(1.0 / (2 * j + 1) for j in range(1, 12))
_L3, _L5, _L7, _L9, _L11, _L13, _L15, _L17, _L19, _L21, _L23 = _L


def fast_log1p(x: float) -> float:
    """log(1 + x) for x > -1, branch-free: exact power-of-two scaling, an atanh series (rel error ~2e-16)."""
    u = 1.0 + x
    m = u
    k = 0.0
    # bring m into [1, 2) by exact scalings by 2^j (u in [2^-64, 2^1024))
    big = m >= 1.3407807929942597e154
    m = m * 7.458340731200207e-155 if big else m
    k = k + 512.0 if big else k
    big = m >= 1.157920892373162e77
    m = m * 8.636168555094445e-78 if big else m
    k = k + 256.0 if big else k
    big = m >= 3.402823669209385e38
    m = m * 2.938735877055719e-39 if big else m
    k = k + 128.0 if big else k
    big = m >= 1.8446744073709552e19
    m = m * 5.421010862427522e-20 if big else m
    k = k + 64.0 if big else k
    big = m >= 4294967296.0
    m = m * 2.3283064365386963e-10 if big else m
    k = k + 32.0 if big else k
    big = m >= 65536.0
    m = m * 1.52587890625e-05 if big else m
    k = k + 16.0 if big else k
    big = m >= 256.0
    m = m * 0.00390625 if big else m
    k = k + 8.0 if big else k
    big = m >= 16.0
    m = m * 0.0625 if big else m
    k = k + 4.0 if big else k
    big = m >= 4.0
    m = m * 0.25 if big else m
    k = k + 2.0 if big else k
    big = m >= 2.0
    m = m * 0.5 if big else m
    k = k + 1.0 if big else k
    small = m < 1.0842021724855044e-19
    m = m * 1.8446744073709552e19 if small else m
    k = k - 64.0 if small else k
    small = m < 4.656612873077393e-10
    m = m * 4294967296.0 if small else m
    k = k - 32.0 if small else k
    small = m < 3.0517578125e-05
    m = m * 65536.0 if small else m
    k = k - 16.0 if small else k
    small = m < 0.0078125
    m = m * 256.0 if small else m
    k = k - 8.0 if small else k
    small = m < 0.125
    m = m * 16.0 if small else m
    k = k - 4.0 if small else k
    small = m < 0.5
    m = m * 4.0 if small else m
    k = k - 2.0 if small else k
    small = m < 1.0
    m = m * 2.0 if small else m
    k = k - 1.0 if small else k
    half = m > _SQRT2
    m = 0.5 * m if half else m
    k = k + 1.0 if half else k
    s = (m - 1.0) / (m + 1.0)
    s2 = s * s
    q = _L15 + s2 * (_L17 + s2 * (_L19 + s2 * (_L21 + s2 * _L23)))
    q = _L3 + s2 * (_L5 + s2 * (_L7 + s2 * (_L9 + s2 * (_L11 + s2 * (_L13 + s2 * q)))))
    log_u = k * _LN2_HI + (k * _LN2_LO + 2.0 * s * (1.0 + s2 * q))
    # correct for the rounding of 1 + x (Goldberg): log1p(x) = log(u) x / (u - 1)
    um1 = u - 1.0
    return x if um1 == 0.0 else log_u * (x / um1)


#: Angles (rad) for which :func:`mod_two_pi_near` equals ``x % TWO_PI`` bit for bit.
MOD_RANGE = (-physics.TWO_PI, 2.0 * physics.TWO_PI)


def mod_two_pi_near(x: float) -> float:
    """``x % TWO_PI`` (Python's float modulo) for x in MOD_RANGE, without fmod (so it vectorizes).

    Bit for bit: in [2pi, 4pi) both subtract 2pi exactly (Sterbenz), in [-2pi, 0) both add
    2pi with one rounding, in [0, 2pi) both return x. Callers check the range.
    """
    y = x - physics.TWO_PI if x >= physics.TWO_PI else x
    return y + physics.TWO_PI if y < 0.0 else y + 0.0  # + 0.0: -0.0 % 2pi is +0.0


#: The names of the ``xp`` namespace the compiled per-env code gets: SCALAR's
#: names (plus log1p); a namedtuple of compiled scalar functions (numba passes
#: it around at no cost).
XP_FIELDS = tuple(dict.fromkeys((*vars(SCALAR), "log1p")))
XPNamespace = namedtuple("XPNamespace", XP_FIELDS)

_TWO_PI = physics.TWO_PI
_TAYLOR_MAX = physics.TAYLOR_MAX_OFFSET

_KERNELS: dict[Any, Any] = {}
_REGISTERED = False


def weights_tuple(weights: task.RewardWeights) -> Weights:
    """The reward weights as the namedtuple the kernels take."""
    return Weights(*(float(getattr(weights, f)) for f in WEIGHTS_FIELDS))


def _numba() -> Any:  # pragma: no cover - needs numba
    import numba

    return numba


def _register() -> None:  # pragma: no cover - needs numba
    global _REGISTERED
    if _REGISTERED:
        return
    import llvmlite.binding as llvm
    from numba.extending import register_jitable

    # Let LLVM unroll the (short, constant-count) RK4 substep loop, so that the loop over
    # the envs is innermost and gets vectorized (AVX2/AVX-512): 5-8x faster on this kernel.
    llvm.set_option("lorentz_gym", "-unroll-threshold=5000")
    llvm.set_option("lorentz_gym", "-inline-threshold=5000")
    llvm.set_option("lorentz_gym", "-runtime-memory-check-threshold=4096")
    llvm.set_option("lorentz_gym", "-pragma-vectorize-memory-check-threshold=4096")
    for fn in (
        _reduce,
        mod_two_pi_near,
        fast_log1p,
        physics.acceleration_from_sincos,
        physics.sincos_direct,
        physics.sincos_shift,
        physics.rk4_step_sincos,
        physics.potential,
        physics.energy,
        physics.distance,
        task.equilibrium_alpha,
        task.target_energy_error,
        task.observation_components,
        task.reward,
    ):
        register_jitable(inline="always")(fn)

    # wrap_angle's ``(x + pi) % 2pi - pi`` calls fmod, which does not vectorize. The compiled code
    # uses mod_two_pi_near instead: bit for bit the same for x + pi in MOD_RANGE, which the vector
    # env checks before it uses the kernel (theta in [-pi, 3pi), target in [0, 2pi]).
    from numba.extending import overload

    @overload(physics.wrap_angle, inline="always")
    def _wrap_angle(x):  # noqa: ANN001, ANN202 - numba typing hook
        def impl(x):  # noqa: ANN001, ANN202
            return mod_two_pi_near(x + math.pi) - math.pi

        return impl

    _REGISTERED = True


def _xp(fast_trig: bool) -> XPNamespace:  # pragma: no cover - needs numba
    """The compiled xp namespace: libm's functions, or the polynomial sin/cos/tanh above."""
    key = ("xp", fast_trig)
    if key not in _KERNELS:
        _register()
        jit = _numba().njit(inline="always", error_model="numpy")
        funcs = {}
        for name in XP_FIELDS:
            fn = getattr(SCALAR, name, None) or getattr(math, name)
            if fn in (min, max):
                funcs[name] = jit((lambda f: lambda a, b: f(a, b))(fn))
            else:
                funcs[name] = jit((lambda f: lambda x: f(x))(fn))
        if fast_trig:
            funcs.update(sin=jit(fast_sin), cos=jit(fast_cos), tanh=jit(fast_tanh), log1p=jit(lambda x: fast_log1p(x)))
        _KERNELS[key] = XPNamespace(**funcs)
    return _KERNELS[key]


def _build_vector_step(substeps: int, taylor: bool, fast_trig: bool) -> Any:  # pragma: no cover - needs numba
    """Compile the vector env's step for a fixed ``substeps`` and stage trigonometry."""
    xp_ns = _xp(fast_trig)
    two_pi = _TWO_PI
    sincos_at = physics.sincos_shift if taylor else physics.sincos_direct
    rk4 = physics.rk4_step_sincos
    observation_components = task.observation_components
    target_energy_error = task.target_energy_error
    reward = task.reward
    energy = physics.energy
    distance = physics.distance
    mod_two_pi = mod_two_pi_near

    @_numba().njit(nogil=True, error_model="numpy")
    def vector_step(
        theta,
        theta_dot,
        target,
        alpha,
        e_err,
        stepping,
        noise_theta,
        noise_rate,
        use_noise,
        true_R,
        R,
        omega0,
        dt,
        max_rate,
        alpha_max,
        tol,
        weights,
    ):
        """One env-step of every env with ``stepping[i]`` (the others were just reset: obs/info only).

        Returns ``(rows, obs)``: ``rows`` are 9 float64 arrays (n,): the new theta (rad), theta_dot
        (rad/s) and energy error, the reward, terminated (0/1), info theta, energy, distance,
        is_success (0/1); ``obs`` (n, 8) float32. Every loop writes its own arrays, so that LLVM
        can prove them disjoint and vectorize the loops.
        """
        xp = xp_ns
        n = theta.shape[0]
        rate_limit = max_rate * omega0
        tumble = weights.tumble
        obs = np.empty((n, 8), dtype=np.float32)
        p0 = np.empty(n)
        p1 = np.empty(n)
        o0 = np.empty(n)
        o1 = np.empty(n)
        o2 = np.empty(n)
        o3 = np.empty(n)
        o4 = np.empty(n)
        o5 = np.empty(n)
        o6 = np.empty(n)
        o7 = np.empty(n)
        o8 = np.empty(n)
        for i in range(n):
            th0 = theta[i]
            p0[i], p1[i], _, _ = rk4(
                th0, theta_dot[i], xp.sin(th0), xp.cos(th0), alpha[i], true_R, dt, substeps, xp, sincos_at, False
            )
        # pass 2..: wrapping and the task functions, one per loop (each loop vectorizes; one big loop does not)
        for i in range(n):
            st = stepping[i]
            th = mod_two_pi(p0[i]) if st else theta[i]
            w = p1[i] if st else theta_dot[i]
            o0[i] = th
            o1[i] = w
            o2[i] = target_energy_error(th, w, target[i], R, xp)
        for i in range(n):
            d = distance(o0[i], o1[i], target[i], omega0, xp)
            o7[i] = d
            o8[i] = 1.0 if d <= tol else 0.0
        for i in range(n):
            st = stepping[i]
            term = (abs(o1[i]) > rate_limit) & st
            r = reward(o7[i], e_err[i], o2[i], alpha[i], alpha_max, tol, weights, xp)
            r = r - tumble if term else r
            o3[i] = r if st else 0.0
            o4[i] = 1.0 if term else 0.0
        for i in range(n):
            th = o0[i]
            o6[i] = energy(th, o1[i], alpha[i], true_R, xp)
            y = mod_two_pi(th)
            o5[i] = 0.0 if y >= two_pi else y
        for i in range(n):
            th = o0[i] + noise_theta[i] if use_noise else o0[i]
            w = o1[i] + noise_rate[i] * omega0 if use_noise else o1[i]
            o = observation_components(th, w, target[i], R, omega0, max_rate, xp)
            obs[i, 0] = o[0]
            obs[i, 1] = o[1]
            obs[i, 2] = o[2]
            obs[i, 3] = o[3]
            obs[i, 4] = o[4]
            obs[i, 5] = o[5]
            obs[i, 6] = o[6]
            obs[i, 7] = o[7]
        return (o0, o1, o2, o3, o4, o5, o6, o7, o8), obs

    return vector_step


def _build_single_step(substeps: int) -> Any:  # pragma: no cover - needs numba
    """Compile the single env's step on scalars for a fixed ``substeps`` (libm's sin/cos/tanh/log1p)."""
    xp_ns = _xp(False)
    two_pi = _TWO_PI
    taylor_max = _TAYLOR_MAX
    h = 1.0 / substeps  # times dt below
    shift = physics.sincos_shift
    direct = physics.sincos_direct
    rk4 = physics.rk4_step_sincos
    observation_components = task.observation_components
    target_energy_error = task.target_energy_error
    reward = task.reward
    energy = physics.energy
    distance = physics.distance

    @_numba().njit(nogil=True, error_model="python")
    def single_step(p, theta, theta_dot, target, alpha, e_before, noise_theta, noise_rate):
        """One step of the single env on floats; ``target`` must lie in [0, 2pi] (the compiled wrap_angle).

        ``p`` is the float64 array of :func:`single_step_params`; the kernel writes the observation
        of the new state (plus the noise ``noise_theta``, rad, and ``noise_rate``, units of omega0)
        into ``p[SINGLE_OBS_SLICE]``. Returns the new theta (rad, in [0, 2pi]), theta_dot (rad/s),
        energy error, the reward, terminated, and the info's theta (rad, in [0, 2pi)), q_over_m
        (C/kg), energy (s^-2), distance and is_success.
        """
        xp = xp_ns
        true_R = p[0]
        R = p[1]
        omega0 = p[2]
        dt = p[3]
        max_rate = p[4]
        alpha_max = p[5]
        tol = p[6]
        weights = Weights(p[7], p[8], p[9], p[10], p[11], p[12])
        s0 = xp.sin(theta)
        c0 = xp.cos(theta)
        # the stage offsets are at most h * max |theta_dot| over the step (the vector env's bound)
        w_max = abs(theta_dot) + dt * true_R * (2.0 + abs(alpha))
        if dt * h * w_max <= taylor_max:
            th1, w, _, _ = rk4(theta, theta_dot, s0, c0, alpha, true_R, dt, substeps, xp, shift, False)
        else:
            th1, w, _, _ = rk4(theta, theta_dot, s0, c0, alpha, true_R, dt, substeps, xp, direct, False)
        th = th1 % two_pi
        e_new = target_energy_error(th, w, target, R, xp)
        d = distance(th, w, target, omega0, xp)
        terminated = abs(w) > max_rate * omega0
        r = reward(d, e_before, e_new, alpha, alpha_max, tol, weights, xp)
        if terminated:
            r = r - weights.tumble
        o = observation_components(th + noise_theta, w + noise_rate * omega0, target, R, omega0, max_rate, xp)
        for k in range(8):
            p[16 + k] = o[k]
        return (
            th,
            w,
            e_new,
            r,
            terminated,
            0.0 if th >= two_pi else th,
            alpha / p[13],
            energy(th, w, alpha, true_R, xp),
            d,
            d <= tol,
        )

    return single_step


def _build_rk4_batch(substeps: int, taylor: bool, fast_trig: bool) -> Any:  # pragma: no cover - needs numba
    xp_ns = _xp(fast_trig)
    sincos_at = physics.sincos_shift if taylor else physics.sincos_direct
    rk4 = physics.rk4_step_sincos

    @_numba().njit(nogil=True, error_model="numpy")
    def rk4_batch(theta, theta_dot, alpha, R, dt):
        xp = xp_ns
        n = theta.shape[0]
        th_out = np.empty(n)
        w_out = np.empty(n)
        for i in range(n):
            th = theta[i]
            th1, w1, _, _ = rk4(
                th, theta_dot[i], xp.sin(th), xp.cos(th), alpha[i], R, dt, substeps, xp, sincos_at, False
            )
            th_out[i] = th1
            w_out[i] = w1
        return th_out, w_out

    return rk4_batch


def vector_step_kernel(substeps: int, taylor: bool, fast_trig: bool = True) -> Any:
    """The compiled vector-env step for ``substeps`` RK4 steps (compiled on first use, then cached)."""
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    key = ("step", int(substeps), bool(taylor), bool(fast_trig))
    if key not in _KERNELS:
        _KERNELS[key] = _build_vector_step(int(substeps), bool(taylor), bool(fast_trig))
    return _KERNELS[key]


#: Where :func:`single_step_kernel`'s kernel writes the observation in its parameter array.
SINGLE_OBS_SLICE = slice(16, 24)


def single_step_params(
    true_R: float,
    R: float,
    omega0: float,
    dt: float,
    max_rate: float,
    alpha_max: float,
    success_tolerance: float,
    weights: task.RewardWeights,
    alpha_per_q_over_m: float,
) -> np.ndarray:
    """The float64 parameter array of the single-env kernel (one array: cheaper to pass than 14 floats).

    ``true_R``, ``R`` in s^-2, ``omega0`` in rad/s, ``dt`` in s, ``alpha_per_q_over_m`` in kg/C;
    ``[16:24]`` receives the observation.
    """
    p = np.zeros(24)
    p[:7] = (true_R, R, omega0, dt, max_rate, alpha_max, success_tolerance)
    p[7:13] = weights_tuple(weights)
    p[13] = alpha_per_q_over_m
    return p


def single_step_kernel(substeps: int) -> Any:
    """The compiled single-env step for ``substeps`` RK4 steps (compiled on first use, then cached).

    The core's RK4 (:func:`~lorentz_gym.physics.rk4_step_sincos`) with the Taylor stage
    trigonometry when every stage offset is within
    :data:`~lorentz_gym.physics.TAYLOR_MAX_OFFSET`, else the direct one; then the task
    functions, all on floats with libm's sin/cos/tanh/log1p. Compiling takes a few seconds.
    """
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    key = ("single", int(substeps))
    if key not in _KERNELS:
        kernel = _build_single_step(int(substeps))
        kernel(np.ones(24), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # compile now (the env's argument types)
        _KERNELS[key] = kernel
    return _KERNELS[key]


def rk4_batch_kernel(substeps: int, taylor: bool, fast_trig: bool = True) -> Any:
    """Compiled RK4 over arrays, ``f(theta, theta_dot, alpha, R, dt) -> (theta, theta_dot)`` (for tests)."""
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    key = ("rk4", int(substeps), bool(taylor), bool(fast_trig))
    if key not in _KERNELS:
        _KERNELS[key] = _build_rk4_batch(int(substeps), bool(taylor), bool(fast_trig))
    return _KERNELS[key]


def backend_name(requested: Any) -> str:
    """Resolve a ``backend`` argument ("auto", "numba" or "numpy") to the one used."""
    if requested not in ("auto", "numba", "numpy"):
        raise ValueError(f"backend must be one of 'auto', 'numba', 'numpy', got {requested!r}")
    if requested == "auto":
        return "numba" if AVAILABLE else "numpy"
    if requested == "numba" and not AVAILABLE:
        raise ValueError("backend='numba' needs numba (pip install lorentz-gym[fast]); use 'numpy' or 'auto'")
    return requested
