"""Optional numba backend of ``LorentzPendulumEccentric-v0``: the eccentric transition, compiled.

Not a second copy of anything: :func:`lorentz_gym.eccentric.advance_eccentric` (with
:func:`lorentz_gym.orbit.pitch_rates_from_sincos` written out in it), :func:`lorentz_gym.task.outcome`
and :func:`lorentz_gym.eccentric.eccentric_transition` are compiled as they are (``register_jitable``),
with one of :mod:`lorentz_gym.fast`'s namespaces of compiled scalar functions, ``sincos_pair`` added
(:data:`EccXPNamespace`), as ``xp``. The kernels
add only the call boundary (the constants as one float64 array, :func:`consts_array`) and the loops:

* the single-env kernel is :func:`single_step_flat` (the single env's numba step) with libm's
  functions and Python's float modulo (``fast._xp(False, ...)``), valid for every angle, the stage
  trigonometry by angle addition where :func:`lorentz_gym.eccentric.stage_offsets_small_eccentric`
  holds (else direct), and the RK4 substep count read at run time (a quick compile);
* the vector kernel is built as v0's (:func:`lorentz_gym.fast.vector_step_kernel`): the substep
  count a compile-time constant (LLVM unrolls the RK4), the branch-free polynomial sin/cos/tanh/log1p
  and the fmod-free ``mod_two_pi`` (``fast._xp(True, taylor)``), the stage sines and cosines of theta
  and nu by angle addition where :func:`lorentz_gym.eccentric.stage_offsets_small_eccentric` allows,
  and the transition split into two loops over the envs (advance, then outcome), so that both have no
  calls and vectorize (AVX2/AVX-512). The vector env checks the angle ranges this needs and falls
  back to the numpy path otherwise (:class:`lorentz_gym.eccentric_vector.LorentzPendulumEccentricVectorEnv`).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from lorentz_gym import eccentric, fast, orbit, task
from lorentz_gym.eccentric import ECC_OBS_DIM, EccentricConsts

__all__ = [
    "AVAILABLE",
    "SINGLE_STEP_FIELDS",
    "consts_array",
    "single_step_flat",
    "single_step_kernel",
    "vector_step_kernel",
]

#: True when numba is importable (the ``fast`` extra).
AVAILABLE = fast.AVAILABLE

#: What the single-env kernel returns, in order (the observation goes into the caller's array).
SINGLE_STEP_FIELDS = (
    "theta",
    "theta_dot",
    "energy_error",
    "true_anomaly",
    "reward",
    "terminated",
    "distance",
    "is_success",
    "theta_wrapped",
    "energy",
    "q_over_m",
    "radius",
)

_N_STEP = len(fast.CONSTS_LEAVES)
_KERNELS: dict[Any, Any] = {}
_REGISTERED = False


def consts_array(consts: EccentricConsts) -> np.ndarray:
    """``consts`` flattened to float64: :func:`lorentz_gym.fast.consts_array` of the step, the orbit, R_scale
    (the derived ``rk4`` is computed again from them by the kernels' unpacker)."""
    return np.concatenate([fast.consts_array(consts.step), np.array([*consts.orbit, consts.R_scale], dtype=np.float64)])


def _step_unpacker() -> Any:
    """``p -> StepConsts`` (the inverse of :func:`lorentz_gym.fast.consts_array`) with ``substeps`` read from ``p``.

    Generated from the NamedTuple fields as :func:`lorentz_gym.fast._consts_unpacker` does, but
    ``substeps`` stays a run-time value (the single-env kernel: no unrolling, a quick compile; the
    vector kernel uses :func:`lorentz_gym.fast._consts_unpacker`'s compile-time constant).
    """
    index = {path: i for i, path in enumerate(fast.CONSTS_LEAVES)}
    weights = ", ".join(f"p[{index[('weights', name)]}]" for name in task.WeightValues._fields)
    parts = []
    for name in task.StepConsts._fields:
        if name == "weights":
            parts.append(f"WeightValues({weights})")
        elif name == "substeps":
            parts.append(f"int(p[{index[(name,)]}])")
        else:
            parts.append(f"p[{index[(name,)]}]")
    code = f"def unpack(p):\n    return StepConsts({', '.join(parts)})\n"
    scope = {"StepConsts": task.StepConsts, "WeightValues": task.WeightValues}
    exec(compile(code, "<lorentz_gym.eccentric_fast consts unpacker>", "exec"), scope)
    return scope["unpack"]


def _unpacker(substeps: int, constant: bool = False) -> Any:  # pragma: no cover - needs numba
    """A compiled ``p -> EccentricConsts`` (the inverse of :func:`consts_array`).

    ``substeps`` is read from ``p``, or, with ``constant``, compiled in as ``substeps``.
    """
    numba = fast._numba()
    step = numba.njit(inline="always")(fast._consts_unpacker(substeps) if constant else _step_unpacker())
    k = _N_STEP
    OrbitConstants = orbit.OrbitConstants
    Consts = EccentricConsts

    rk4 = eccentric.eccentric_rk4_constants

    @numba.njit(inline="always")
    def unpack(p):  # noqa: ANN001, ANN202
        st = step(p[:k])
        orb = OrbitConstants(p[k], p[k + 1], p[k + 2], p[k + 3], p[k + 4], p[k + 5], p[k + 6])
        return Consts(st, orb, p[k + 7], rk4(st, orb, p[k + 7]))

    return unpack


#: the writer of EccentricStepResult rows (generated from its fields, as v0's)
_write = fast.result_writer(eccentric.EccentricStepResult, eccentric.EccentricState)

#: :data:`lorentz_gym.fast.XPNamespace` with ``sincos_pair`` and ``advance``
#: (:func:`lorentz_gym.eccentric.eccentric_namespace`'s names): the compiled ``xp`` of the eccentric kernels.
EccXPNamespace = namedtuple("EccXPNamespace", (*fast.XP_FIELDS, "sincos_pair", "advance"))


def _ecc_xp(xp: Any) -> Any:  # pragma: no cover - needs numba
    """The compiled namespace ``xp`` (:func:`lorentz_gym.fast._xp`) with the generic
    :func:`lorentz_gym.eccentric.sincos_pair` (two ``xp.sincos_at``, inlined) and
    :func:`lorentz_gym.eccentric.advance_eccentric` (compiled as its own function) added."""
    key = ("pair",)
    if key not in _KERNELS:
        njit = fast._numba().njit
        _KERNELS[key] = (
            njit(inline="always", error_model="numpy")(eccentric.sincos_pair),
            njit(error_model="numpy")(eccentric.advance_eccentric),
        )
    return EccXPNamespace(*xp, *_KERNELS[key])


def _register() -> None:  # pragma: no cover - needs numba
    global _REGISTERED
    if _REGISTERED:
        return
    fast._register()
    from numba.extending import register_jitable

    # the RK4 is compiled as its own functions, not inlined into the kernels by numba's IR
    # inliner (16 inlined stages take minutes to compile); LLVM inlines what pays
    for fn in (eccentric.eccentric_accel, eccentric.advance_eccentric, single_step_flat):
        register_jitable(fn)
    for fn in (
        orbit.orbit_radius,
        orbit.pitch_rates_from_sincos,
        eccentric._wrap,
        eccentric._with_orbit,
        eccentric.orbit_phase,
        eccentric.eccentric_step,
        eccentric.eccentric_rate_bounds,
        eccentric.eccentric_rk4_constants,
        eccentric.stage_offset_bound,
        eccentric.stage_offsets_small_eccentric,
        eccentric.eccentric_transition,
        eccentric.eccentric_initial_state,
        eccentric.eccentric_reset_result,
    ):
        register_jitable(inline="always")(fn)
    register_jitable(_write)  # not inlined by numba's IR inliner (see lorentz_gym.fast._write_result)
    _REGISTERED = True


def single_step_flat(
    consts: EccentricConsts,
    theta: float,
    theta_dot: float,
    target: float,
    energy_error: float,
    nu: float,
    alpha: float,
    noise_theta: float,
    noise_rate: float,
    obs_out: np.ndarray,
    xp: Any,
) -> tuple[Any, ...]:
    """:func:`~lorentz_gym.eccentric.eccentric_transition` on floats, flattened for a cheap call boundary.

    Writes the observation into ``obs_out`` (float32, length 10) and returns the values named by
    :data:`SINGLE_STEP_FIELDS`. Compiled, it is the single env's numba step
    (:func:`single_step_kernel`); the reference step calls the transition's parts itself
    (:func:`~lorentz_gym.eccentric.eccentric_step`, :func:`~lorentz_gym.eccentric.orbit_phase`), and
    ``single_step_flat(..., xp=ECC_SCALAR)`` gives the same values.
    """
    state = eccentric.EccentricState(theta, theta_dot, target, energy_error, nu)
    res = eccentric.eccentric_transition(state, alpha, consts, xp, noise_theta, noise_rate)
    obs = res.obs
    for k in range(len(obs)):
        obs_out[k] = obs[k]
    s = res.state
    return (
        s.theta,
        s.theta_dot,
        s.energy_error,
        s.true_anomaly,
        res.reward,
        res.terminated,
        res.distance,
        res.is_success,
        res.theta_wrapped,
        res.energy,
        res.q_over_m,
        res.radius,
    )


def _build_single(substeps: int) -> Any:  # pragma: no cover - needs numba
    _register()
    xp_direct = _ecc_xp(fast._xp(False, False))
    xp_taylor = _ecc_xp(fast._xp(False, True))
    unpack = _unpacker(substeps)
    small = eccentric.stage_offsets_small_eccentric
    step = single_step_flat

    @fast._numba().njit(nogil=True, error_model="python")
    def single_step(p, theta, theta_dot, target, energy_error, nu, alpha, noise_theta, noise_rate, obs_out):  # noqa: ANN001, ANN202
        consts = unpack(p)
        if small(abs(theta_dot), abs(alpha), consts):  # the stage trigonometry by angle addition where valid
            return step(consts, theta, theta_dot, target, energy_error, nu, alpha, noise_theta, noise_rate, obs_out,
                        xp_taylor)  # fmt: skip
        return step(consts, theta, theta_dot, target, energy_error, nu, alpha, noise_theta, noise_rate, obs_out,
                    xp_direct)  # fmt: skip

    return single_step


def single_step_kernel(substeps: int) -> Any:
    """The compiled single-env step ``f(consts_array, theta, theta_dot, target, energy_error, nu, alpha,
    noise_theta, noise_rate, obs_out) -> values of SINGLE_STEP_FIELDS`` (compiled on first use, cached)."""
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    key = ("single", int(substeps))
    if key not in _KERNELS:
        _KERNELS[key] = _build_single(int(substeps))
    return _KERNELS[key]


def _build_vector(substeps: int, taylor: bool, short: bool) -> Any:  # pragma: no cover - needs numba
    _register()
    xp = fast._xp(True, taylor)
    if short:  # the short angle-addition polynomials (stage offsets <= SHORT_SHIFT_MAX_OFFSET)
        xp = xp._replace(
            sincos_at=fast._numba().njit(inline="always", error_model="numpy")(eccentric.sincos_shift_short)
        )
    xp = _ecc_xp(xp)
    unpack = _unpacker(substeps, constant=True)
    advance = eccentric.advance_eccentric
    outcome = task.outcome
    with_orbit = eccentric._with_orbit
    initial_state = eccentric.eccentric_initial_state
    reset_result = eccentric.eccentric_reset_result
    TaskState = task.TaskState
    State = eccentric.EccentricState
    Result = eccentric.EccentricStepResult
    write = _write
    obs_dim = ECC_OBS_DIM

    @fast._numba().njit(nogil=True, error_model="numpy")
    def vector_step(p, theta, theta_dot, target, energy_error, nu, alpha, noise_theta, noise_rate, reset_idx):  # noqa: ANN001, ANN202
        """:func:`~lorentz_gym.eccentric.eccentric_transition` for every env, as two loops (both vectorize);
        the envs in ``reset_idx`` get :func:`~lorentz_gym.eccentric.eccentric_reset_result` instead."""
        consts = unpack(p)
        n = theta.shape[0]
        out = Result(
            State(np.empty(n), np.empty(n), target, np.empty(n), np.empty(n)),
            np.empty(n),
            np.empty(n, dtype=np.bool_),
            np.empty(n),
            np.empty(n, dtype=np.bool_),
            np.empty(n),
            np.empty(n),
            np.empty(n),
            np.empty(n),
            np.empty((n, obs_dim), dtype=np.float32),
        )
        th = np.empty(n)
        w = np.empty(n)
        nu1 = np.empty(n)
        for i in range(n):  # eccentric_transition = advance_eccentric, then outcome + the orbit's outputs
            th[i], w[i], nu1[i] = advance(theta[i], theta_dot[i], nu[i], alpha[i], consts, xp)
        for i in range(n):
            state = TaskState(theta[i], theta_dot[i], target[i], energy_error[i], alpha[i])
            res = outcome(state, alpha[i], th[i], w[i], consts.step, xp, noise_theta[i], noise_rate[i])
            write(with_orbit(res, nu1[i], consts, xp), i, out)
        for i in reset_idx:
            fresh = initial_state(theta[i], theta_dot[i], target[i], nu[i], consts, xp)
            write(reset_result(fresh, consts, xp, noise_theta[i], noise_rate[i]), i, out)
        return out

    return vector_step


def vector_step_kernel(substeps: int, taylor: bool = False, short: bool = False) -> Any:
    """The compiled vector-env step ``f(consts_array, theta, theta_dot, target, energy_error, nu, alpha,
    noise_theta, noise_rate, reset_idx) -> EccentricStepResult`` of arrays (``obs`` (n, 10) float32).

    Valid while every angle it sees is in [0, 2pi] plus a step's change below pi (theta, target and
    nu; ``mod_two_pi_near``'s range); ``taylor`` (the stage trigonometry by angle addition) only where
    :func:`~lorentz_gym.eccentric.stage_offsets_small_eccentric` holds for every env, ``short`` (its
    short polynomials, :func:`~lorentz_gym.eccentric.sincos_shift_short`) only where
    :func:`~lorentz_gym.eccentric.stage_offset_bound` is at most ``SHORT_SHIFT_MAX_OFFSET``.
    """
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    short = bool(short)
    taylor = bool(taylor) or short
    key = ("vector", int(substeps), taylor, short)
    if key not in _KERNELS:
        _KERNELS[key] = _build_vector(int(substeps), taylor, short)
    return _KERNELS[key]
