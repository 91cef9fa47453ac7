"""Optional numba backend of ``LorentzPendulumEccentric-v0``: the eccentric transition, compiled.

Not a second copy of anything: :func:`lorentz_gym.eccentric.eccentric_transition` (and through it
:mod:`lorentz_gym.orbit`'s right-hand side and :func:`lorentz_gym.task.outcome`) is compiled as it
is (``register_jitable``), with :mod:`lorentz_gym.fast`'s namespace of libm functions as ``xp``
(``fast._xp(False, False)``: libm's sin/cos/tanh/log1p, Python's float modulo, so it is valid for
every angle, and the loop over the envs is not vectorized). The kernels add only the call
boundary: the constants as one float64 array (:func:`consts_array`) and the loops over the envs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lorentz_gym import eccentric, fast, orbit, task
from lorentz_gym.eccentric import ECC_OBS_DIM, EccentricConsts

__all__ = ["AVAILABLE", "SINGLE_STEP_FIELDS", "consts_array", "single_step_kernel", "vector_step_kernel"]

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
    """``consts`` flattened to float64: :func:`lorentz_gym.fast.consts_array` of the step, the orbit, R_scale."""
    return np.concatenate([fast.consts_array(consts.step), np.array([*consts.orbit, consts.R_scale], dtype=np.float64)])


def _step_unpacker() -> Any:
    """``p -> StepConsts`` (the inverse of :func:`lorentz_gym.fast.consts_array`) with ``substeps`` read from ``p``.

    Generated from the NamedTuple fields as :func:`lorentz_gym.fast._consts_unpacker` does, but
    ``substeps`` stays a run-time value: LLVM then does not unroll the 4-stage eccentric RK4
    ``substeps`` times (which made the compile take minutes).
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


def _unpacker(substeps: int) -> Any:  # pragma: no cover - needs numba
    """A compiled ``p -> EccentricConsts`` (the inverse of :func:`consts_array`); ``substeps`` is read from ``p``."""
    numba = fast._numba()
    step = numba.njit(inline="always")(_step_unpacker())
    k = _N_STEP
    OrbitConstants = orbit.OrbitConstants
    Consts = EccentricConsts

    @numba.njit(inline="always")
    def unpack(p):  # noqa: ANN001, ANN202
        return Consts(
            step(p[:k]),
            OrbitConstants(p[k], p[k + 1], p[k + 2], p[k + 3], p[k + 4], p[k + 5], p[k + 6]),
            p[k + 7],
        )

    return unpack


#: the writer of EccentricStepResult rows (generated from its fields, as v0's)
_write = fast.result_writer(eccentric.EccentricStepResult, eccentric.EccentricState)


def _register() -> None:  # pragma: no cover - needs numba
    global _REGISTERED
    if _REGISTERED:
        return
    fast._register()
    from numba.extending import register_jitable

    # the RK4 is compiled as its own functions, not inlined into the kernels by numba's IR
    # inliner (16 inlined stages take minutes to compile); LLVM inlines what pays
    for fn in (eccentric.eccentric_accel, eccentric.advance_eccentric):
        register_jitable(fn)
    for fn in (
        orbit.orbit_radius,
        orbit.true_anomaly_rate,
        orbit.eccentric_pitch_accel,
        eccentric._wrap,
        eccentric._with_orbit,
        eccentric.eccentric_transition,
        eccentric.eccentric_initial_state,
        eccentric.eccentric_reset_result,
    ):
        register_jitable(inline="always")(fn)
    register_jitable(_write)  # not inlined by numba's IR inliner (see lorentz_gym.fast._write_result)
    _REGISTERED = True


def _build_single(substeps: int) -> Any:  # pragma: no cover - needs numba
    _register()
    xp = fast._xp(False, False)
    unpack = _unpacker(substeps)
    transition = eccentric.eccentric_transition
    State = eccentric.EccentricState

    @fast._numba().njit(nogil=True, error_model="python")
    def single_step(p, theta, theta_dot, target, energy_error, nu, alpha, noise_theta, noise_rate, obs_out):  # noqa: ANN001, ANN202
        consts = unpack(p)
        res = transition(State(theta, theta_dot, target, energy_error, nu), alpha, consts, xp, noise_theta, noise_rate)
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


def _build_vector(substeps: int) -> Any:  # pragma: no cover - needs numba
    _register()
    xp = fast._xp(False, False)
    unpack = _unpacker(substeps)
    transition = eccentric.eccentric_transition
    initial_state = eccentric.eccentric_initial_state
    reset_result = eccentric.eccentric_reset_result
    State = eccentric.EccentricState
    Result = eccentric.EccentricStepResult
    write = _write
    obs_dim = ECC_OBS_DIM

    @fast._numba().njit(nogil=True, error_model="numpy")
    def vector_step(p, theta, theta_dot, target, energy_error, nu, alpha, noise_theta, noise_rate, reset_idx):  # noqa: ANN001, ANN202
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
        for i in range(n):
            state = State(theta[i], theta_dot[i], target[i], energy_error[i], nu[i])
            write(transition(state, alpha[i], consts, xp, noise_theta[i], noise_rate[i]), i, out)
        for i in reset_idx:
            state = initial_state(theta[i], theta_dot[i], target[i], nu[i], consts, xp)
            write(reset_result(state, consts, xp, noise_theta[i], noise_rate[i]), i, out)
        return out

    return vector_step


def vector_step_kernel(substeps: int) -> Any:
    """The compiled vector-env step ``f(consts_array, theta, theta_dot, target, energy_error, nu, alpha,
    noise_theta, noise_rate, reset_idx) -> EccentricStepResult`` of arrays (``obs`` (n, 10) float32)."""
    if not AVAILABLE:
        raise RuntimeError("numba is not installed; install the 'fast' extra: pip install lorentz-gym[fast]")
    key = ("vector", int(substeps))
    if key not in _KERNELS:
        _KERNELS[key] = _build_vector(int(substeps))
    return _KERNELS[key]
