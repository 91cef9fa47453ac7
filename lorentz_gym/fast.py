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

import math
from collections import namedtuple
from typing import Any

import numpy as np

from lorentz_gym import physics, task
from lorentz_gym.backends import NUMBA_AVAILABLE
from lorentz_gym.physics import SCALAR

__all__ = [
    "AVAILABLE",
    "CONSTS_LEAVES",
    "FAST_TRIG_MAX",
    "MOD_RANGE",
    "SINGLE_STEP_FIELDS",
    "consts_array",
    "result_writer",
    "fast_cos",
    "fast_log1p",
    "fast_sin",
    "fast_tanh",
    "mod_two_pi_near",
    "rk4_batch_kernel",
    "single_step_flat",
    "single_step_kernel",
    "vector_step_kernel",
]

#: True when numba is importable (the ``fast`` extra). numba itself is imported
#: only when a kernel is first compiled.
AVAILABLE = NUMBA_AVAILABLE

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


#: The names of the ``xp`` namespace the compiled code gets: SCALAR's names; a namedtuple of
#: compiled scalar functions (numba passes it around at no cost).
XP_FIELDS = tuple(vars(SCALAR))
XPNamespace = namedtuple("XPNamespace", XP_FIELDS)

_TWO_PI = physics.TWO_PI
_KERNELS: dict[Any, Any] = {}
_REGISTERED = False


# -- the kernels' constants: one float64 array, laid out from StepConsts' own fields ----------
def _flat_names(cls: type) -> list[tuple[str, ...]]:
    """Paths of the leaves of a (nested) NamedTuple type, from an instance of its defaults."""
    names: list[tuple[str, ...]] = []
    for name in cls._fields:
        sub = _NESTED.get((cls, name))
        if sub is None:
            names.append((name,))
        else:
            names.extend((name, *path) for path in _flat_names(sub))
    return names


#: the nested NamedTuple fields of StepConsts
_NESTED = {(task.StepConsts, "weights"): task.WeightValues}
#: the leaves of StepConsts, in the order of :func:`consts_array`
CONSTS_LEAVES = tuple(_flat_names(task.StepConsts))


def consts_array(consts: task.StepConsts) -> np.ndarray:
    """``consts`` flattened to a float64 array (order :data:`CONSTS_LEAVES`) for the kernels.

    One array is much cheaper for numba to take per call than a NamedTuple (~0.1 vs ~5 us).
    """
    out = []
    for path in CONSTS_LEAVES:
        value: Any = consts
        for name in path:
            value = getattr(value, name)
        out.append(float(value))
    return np.array(out, dtype=np.float64)


def _consts_unpacker(substeps: int) -> Any:
    """A function ``p -> StepConsts`` (the inverse of :func:`consts_array`) with ``substeps`` a constant.

    Generated from the NamedTuple fields, so that no offset is written by hand; ``substeps`` is
    a compile-time constant so that LLVM unrolls the RK4 substeps (and vectorizes the env loop).
    """
    index = {path: i for i, path in enumerate(CONSTS_LEAVES)}

    def build(cls: type, prefix: tuple[str, ...]) -> str:
        parts = []
        for name in cls._fields:
            path = (*prefix, name)
            sub = _NESTED.get((cls, name))
            if sub is not None:
                parts.append(build(sub, path))
            elif path == ("substeps",):
                parts.append(str(int(substeps)))
            else:
                parts.append(f"p[{index[path]}]")
        return f"{cls.__name__}({', '.join(parts)})"

    source = f"def unpack(p):\n    return {build(task.StepConsts, ())}\n"
    scope = {"StepConsts": task.StepConsts, "WeightValues": task.WeightValues}
    exec(compile(source, f"<lorentz_gym.fast consts unpacker, substeps={substeps}>", "exec"), scope)
    return scope["unpack"]


# -- compilation ----------------------------------------------------------------------------
def _numba() -> Any:  # pragma: no cover - needs numba
    import numba

    return numba


def _register() -> None:  # pragma: no cover - needs numba
    global _REGISTERED
    if _REGISTERED:
        return
    import llvmlite.binding as llvm
    from numba.extending import overload, register_jitable

    # Let LLVM unroll the (short, constant-count) RK4 substep loop, so that the loop over
    # the envs is innermost and gets vectorized (AVX2/AVX-512): 5-8x faster on this kernel.
    llvm.set_option("lorentz_gym", "-unroll-threshold=5000")
    llvm.set_option("lorentz_gym", "-inline-threshold=5000")
    # The one-loop vector step reads 8 arrays and writes 11: allow the runtime alias checks that
    # takes (LLVM's defaults refuse: "too many memory checks needed").
    llvm.set_option("lorentz_gym", "-runtime-memory-check-threshold=100000")
    llvm.set_option("lorentz_gym", "-memory-check-merge-threshold=100000")
    llvm.set_option("lorentz_gym", "-vectorize-memory-check-threshold=100000")
    llvm.set_option("lorentz_gym", "-pragma-vectorize-memory-check-threshold=100000")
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
        physics.energy_from_sincos,
        physics.distance,
        task.equilibrium_alpha,
        task.target_energy_error,
        task._energy_error,
        task.observation_components,
        task._observation,
        task.reward,
        task.stage_offsets_small,
    ):
        register_jitable(inline="always")(fn)
    # The task-level compositions are compiled as functions of their own (LLVM inlines them, given
    # the thresholds above): numba's IR inliner takes minutes on the nested whole-step call tree.
    for fn in (
        task.observe,
        task.initial_state,
        task.advance,
        task.outcome,
        task.transition,
        task.reset_result,
        single_step_flat,
    ):
        register_jitable(fn)
    # not inlined by numba's IR inliner, which drops stores into arrays held in a tuple (numba 0.6x);
    # LLVM inlines it anyway
    register_jitable(_write_result)

    # wrap_angle's ``(x + pi) % 2pi - pi`` calls fmod, which does not vectorize. The compiled code
    # uses mod_two_pi_near instead: bit for bit the same for x + pi in MOD_RANGE, which holds for
    # every angle difference the kernels see (theta and target in [0, 2pi]).
    @overload(physics.wrap_angle, inline="always")
    def _wrap_angle(x):  # noqa: ANN001, ANN202 - numba typing hook
        def impl(x):  # noqa: ANN001, ANN202
            return mod_two_pi_near(x + math.pi) - math.pi

        return impl

    _REGISTERED = True


def _xp(polynomial_trig: bool, taylor: bool) -> XPNamespace:  # pragma: no cover - needs numba
    """The compiled xp namespace.

    ``polynomial_trig``: the branch-free polynomial sin/cos/tanh/log1p above and the fmod-free
    ``mod_two_pi`` (so loops over envs vectorize; the vector kernel), else libm's functions and
    Python's float modulo (the single-env kernel). ``taylor``: the RK4 stage trigonometry by
    angle addition (:func:`~lorentz_gym.physics.sincos_shift`), else direct.
    """
    key = ("xp", polynomial_trig, taylor)
    if key not in _KERNELS:
        _register()
        jit = _numba().njit(inline="always", error_model="numpy")
        two_pi = _TWO_PI
        funcs: dict[str, Any] = {}
        for name in ("sin", "cos", "sqrt", "tanh", "log1p", "abs"):
            funcs[name] = jit((lambda f: lambda x: f(x))(getattr(SCALAR, name)))
        funcs["minimum"] = jit(lambda a, b: min(a, b))
        funcs["maximum"] = jit(lambda a, b: max(a, b))
        funcs["where"] = jit(lambda c, a, b: a if c else b)
        funcs["mod_two_pi"] = jit(lambda x: x % two_pi)
        if polynomial_trig:
            funcs.update(
                sin=jit(fast_sin),
                cos=jit(fast_cos),
                tanh=jit(fast_tanh),
                log1p=jit(lambda x: fast_log1p(x)),
                mod_two_pi=jit(lambda x: mod_two_pi_near(x)),
            )
        funcs["sincos_at"] = jit(physics.sincos_shift if taylor else physics.sincos_direct)
        _KERNELS[key] = XPNamespace(**funcs)
    return _KERNELS[key]


# -- the single env's step at the compiled boundary ----------------------------------------------
#: The values :func:`single_step_flat` returns, in order (the fields of the StepResult it flattens;
#: the observation goes into the caller's float32 array).
SINGLE_STEP_FIELDS = (
    "theta",
    "theta_dot",
    "energy_error",
    "alpha",
    "reward",
    "terminated",
    "distance",
    "is_success",
    "theta_wrapped",
    "energy",
    "q_over_m",
)


def single_step_flat(
    consts: task.StepConsts,
    theta: float,
    theta_dot: float,
    target: float,
    energy_error: float,
    alpha_applied: float,
    alpha: float,
    noise_theta: float,
    noise_rate: float,
    obs_out: np.ndarray,
    xp: Any,
) -> tuple[Any, ...]:
    """:func:`~lorentz_gym.task.transition` on floats, flattened for a cheap call boundary.

    Writes the observation into ``obs_out`` (float32, length 8) and returns the values named by
    :data:`SINGLE_STEP_FIELDS`. Compiled, it is the single env's numba step
    (:func:`single_step_kernel`); the reference path calls ``transition`` itself, and
    ``single_step_flat(..., xp=SCALAR)`` gives the same values.
    """
    res = task.transition(
        task.TaskState(theta, theta_dot, target, energy_error, alpha_applied),
        alpha,
        consts,
        xp,
        noise_theta,
        noise_rate,
    )
    obs_out[:] = res.obs
    state = res.state
    return (
        state.theta,
        state.theta_dot,
        state.energy_error,
        state.alpha,
        res.reward,
        res.terminated,
        res.distance,
        res.is_success,
        res.theta_wrapped,
        res.energy,
        res.q_over_m,
    )


def _build_single_step(substeps: int) -> Any:  # pragma: no cover - needs numba
    xp_direct = _xp(False, False)
    xp_taylor = _xp(False, True)
    unpack = _numba().njit(inline="always")(_consts_unpacker(substeps))
    small = task.stage_offsets_small
    step = single_step_flat

    @_numba().njit(nogil=True, error_model="python")
    def single_step(p, theta, theta_dot, target, energy_error, alpha_applied, alpha, noise_theta, noise_rate, obs_out):
        consts = unpack(p)
        args = (consts, theta, theta_dot, target, energy_error, alpha_applied, alpha, noise_theta, noise_rate, obs_out)
        if small(abs(theta_dot), max(abs(alpha), abs(alpha_applied)), consts):  # two calls: the xp differ in type
            return step(*args, xp_taylor)
        return step(*args, xp_direct)

    return single_step


def single_step_kernel(substeps: int) -> Any:
    """The compiled single-env step: ``f(consts_array, theta, theta_dot, target, energy_error, alpha_applied,
    alpha, noise_theta, noise_rate, obs_out) -> values of SINGLE_STEP_FIELDS`` (compiled on first use, cached).

    :func:`single_step_flat` with libm's sin/cos/tanh/log1p, and the Taylor stage trigonometry
    where :func:`~lorentz_gym.task.stage_offsets_small` allows it (else the direct one).
    Compiling takes a few seconds.
    """
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    key = ("single", int(substeps))
    if key not in _KERNELS:
        kernel = _build_single_step(int(substeps))
        consts = task.StepConsts(
            **{name: 1.0 for name in task.StepConsts._fields},
        )._replace(substeps=int(substeps), obs_noise=0.0, weights=task.RewardWeights().values())
        kernel(consts_array(consts), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, np.zeros(8, np.float32))  # compile now
        _KERNELS[key] = kernel
    return _KERNELS[key]


# -- the vector env's step -------------------------------------------------------------------------
def result_writer(result_cls: type, state_cls: type) -> Any:
    """A function ``write(res, i, out)`` storing a scalar step result as row ``i`` of a batched one.

    Generated from the NamedTuple fields (``result_cls`` with its ``state`` of ``state_cls`` first and
    its ``obs`` last, as :class:`~lorentz_gym.task.StepResult`), so a task variant with other fields
    gets its own writer without a hand-written copy. The target is passed through, not written.
    """
    lines = ["def write(res, i, out):"]
    lines += [f"    out.state.{f}[i] = res.state.{f}" for f in state_cls._fields if f != "target"]
    lines += [f"    out.{f}[i] = res.{f}" for f in result_cls._fields[1:-1]]
    lines += ["    obs = res.obs", "    for k in range(len(obs)):", "        out.obs[i, k] = obs[k]"]
    scope: dict[str, Any] = {}
    exec(compile("\n".join(lines) + "\n", f"<lorentz_gym.fast writer of {result_cls.__name__}>", "exec"), scope)
    return scope["write"]


#: the writer of :class:`~lorentz_gym.task.StepResult` rows
_write_result = result_writer(task.StepResult, task.TaskState)


def _build_vector_step(substeps: int, taylor: bool) -> Any:  # pragma: no cover - needs numba
    xp = _xp(True, taylor)
    unpack = _numba().njit(inline="always")(_consts_unpacker(substeps))
    advance = task.advance
    outcome = task.outcome
    reset_result = task.reset_result
    initial_state = task.initial_state
    write = _write_result
    TaskState = task.TaskState
    StepResult = task.StepResult
    obs_dim = task.OBS_DIM

    @_numba().njit(nogil=True, error_model="numpy")
    def vector_step(
        p, theta, theta_dot, target, energy_error, alpha_applied, alpha, noise_theta, noise_rate, reset_idx
    ):
        """:func:`~lorentz_gym.task.transition` for every env; the envs in ``reset_idx`` get
        :func:`~lorentz_gym.task.reset_result` of their (freshly drawn) state instead."""
        consts = unpack(p)
        n = theta.shape[0]
        out = StepResult(
            TaskState(np.empty(n), np.empty(n), target, np.empty(n), np.empty(n)),
            np.empty(n),
            np.empty(n, dtype=np.bool_),
            np.empty(n),
            np.empty(n, dtype=np.bool_),
            np.empty(n),
            np.empty(n),
            np.empty(n),
            np.empty((n, obs_dim), dtype=np.float32),
        )
        th = np.empty(n)
        w = np.empty(n)
        a = np.empty(n)
        for i in range(n):  # the two stages of task.transition, one loop each (both vectorize)
            th[i], w[i], a[i] = advance(theta[i], theta_dot[i], alpha_applied[i], alpha[i], consts, xp)
        for i in range(n):
            state = TaskState(theta[i], theta_dot[i], target[i], energy_error[i], alpha_applied[i])
            write(outcome(state, a[i], th[i], w[i], consts, xp, noise_theta[i], noise_rate[i]), i, out)
        for i in reset_idx:
            state = initial_state(theta[i], theta_dot[i], target[i], consts, xp)
            write(reset_result(state, consts, xp, noise_theta[i], noise_rate[i]), i, out)
        return out

    return vector_step


def vector_step_kernel(substeps: int, taylor: bool) -> Any:
    """The compiled vector-env step (compiled on first use, then cached).

    ``f(consts_array, theta, theta_dot, target, energy_error, alpha_applied, alpha, noise_theta,
    noise_rate, reset_idx) -> StepResult`` of arrays (``obs`` an (n, 8) float32 array). Valid when every
    angle it sees is in [0, 2pi] plus a step's change below pi (``mod_two_pi_near``'s range);
    ``taylor`` only where :func:`~lorentz_gym.task.stage_offsets_small` holds for every env.
    """
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    key = ("vector", int(substeps), bool(taylor))
    if key not in _KERNELS:
        _KERNELS[key] = _build_vector_step(int(substeps), bool(taylor))
    return _KERNELS[key]


def _build_rk4_batch(substeps: int, taylor: bool) -> Any:  # pragma: no cover - needs numba
    xp = _xp(True, taylor)
    rk4 = physics.rk4_step_sincos

    @_numba().njit(nogil=True, error_model="numpy")
    def rk4_batch(theta, theta_dot, alpha, R, dt):
        n = theta.shape[0]
        th_out = np.empty(n)
        w_out = np.empty(n)
        for i in range(n):
            th = theta[i]
            th1, w1, _, _ = rk4(
                th, theta_dot[i], xp.sin(th), xp.cos(th), alpha[i], R, dt, substeps, xp, xp.sincos_at, False
            )
            th_out[i] = th1
            w_out[i] = w1
        return th_out, w_out

    return rk4_batch


def rk4_batch_kernel(substeps: int, taylor: bool) -> Any:
    """Compiled RK4 over arrays, ``f(theta, theta_dot, alpha, R, dt) -> (theta, theta_dot)`` (for tests)."""
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    key = ("rk4", int(substeps), bool(taylor))
    if key not in _KERNELS:
        _KERNELS[key] = _build_rk4_batch(int(substeps), bool(taylor))
    return _KERNELS[key]
