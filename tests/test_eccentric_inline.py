"""lorentz_gym.eccentric_inline: a helper's calls replaced by its body, the same values bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lorentz_gym.eccentric import (
    ECC_SCALAR,
    EccentricConfig,
    _sincos_pair_direct_float,
    advance_eccentric,
)
from lorentz_gym.eccentric_inline import inline_call


def _helper(a: float, b: float, unused: float, _scale: float = 3.0) -> tuple[float, float]:
    """A docstring, skipped."""
    x = a + b
    x = x * _scale  # a local assigned twice
    return x, a * a


def _caller(p: float, q: float) -> tuple[float, float, float]:
    u, v = _helper(p, q + 1.0, p)
    total = 0.0
    for k in range(3):
        if k:
            u, w = _helper(u - q, 2.0, -k)  # nested, an argument used twice in the helper (a temporary)
            total = total + w
    return u, v, total


def test_inlined_function_gives_the_callers_values_without_the_call():
    fn = inline_call(_caller, {"_helper": _helper})
    assert fn is not _caller and fn.__name__ == "_caller" and fn.__doc__ == _caller.__doc__
    assert "_helper" not in fn.__code__.co_names  # no call of the helper left
    assert fn.__code__.co_firstlineno == _caller.__code__.co_firstlineno  # tracebacks point into the source
    for p, q in [(0.3, -1.7), (2.0, 5.0), (-4.25, 0.125)]:
        assert fn(p, q) == _caller(p, q)


def test_bad_helpers_and_calls_raise():
    def no_tuple(a: float) -> float:
        return a

    def not_assignments(a: float) -> tuple[float]:
        if a:
            a = 2.0
        return (a,)

    def one(a: float) -> tuple[float]:
        return (a,)

    def calls_it_oddly(p: float) -> float:
        (u,) = no_tuple(p, p)  # noqa: F841 - never run
        return p

    def side_effect(p: float) -> float:
        u, v = _helper(p, p, print(p))  # noqa: F841 - never run
        return p

    with pytest.raises(ValueError, match="return"):
        inline_call(calls_it_oddly, {"no_tuple": no_tuple})
    with pytest.raises(ValueError, match="assignments"):
        inline_call(calls_it_oddly, {"no_tuple": not_assignments})
    with pytest.raises(ValueError, match="no statement"):
        inline_call(_caller, {"missing": _helper})
    with pytest.raises(ValueError, match="takes 1"):
        inline_call(calls_it_oddly, {"no_tuple": one})
    with pytest.raises(ValueError, match="plain function"):
        inline_call(calls_it_oddly, {"no_tuple": lambda a: (a,)})  # a lambda: its source is not a def
    with pytest.raises(ValueError, match="side effects"):
        inline_call(side_effect, {"_helper": _helper})


def test_scalar_namespace_runs_advance_eccentric_with_its_pair_inlined():
    # ECC_SCALAR.advance (what the single env's reference step runs) is advance_eccentric with
    # ECC_SCALAR.sincos_pair inlined: the same operations, so the same floats bit for bit
    assert ECC_SCALAR.advance is not advance_eccentric
    assert ECC_SCALAR.sincos_pair is _sincos_pair_direct_float
    assert "_inline0_x" in ECC_SCALAR.advance.__code__.co_varnames  # the first stage pair, inlined
    rng = np.random.default_rng(3)
    for e, substeps in [(0.0, 4), (0.05, 4), (0.3, 3), (0.1, 1)]:
        consts = EccentricConfig.from_kwargs(eccentricity=e, substeps=substeps).consts()
        w0 = consts.step.omega0
        for th, w, nu, alpha in rng.uniform([0, -3 * w0, 0, -3], [2 * math.pi, 3 * w0, 2 * math.pi, 3], (300, 4)):
            want = advance_eccentric(th, w, nu, alpha, consts, ECC_SCALAR)
            assert ECC_SCALAR.advance(th, w, nu, alpha, consts, ECC_SCALAR) == want


def _caller_with_namespace(p: float, ns: object) -> tuple[float, float]:
    u, v = _helper(ns.shift(p), ns.scale, p)  # noqa: F841 - the unused parameter's argument is a name
    return u, v


def test_bound_namespace_attributes_become_constants():
    from types import SimpleNamespace

    ns = SimpleNamespace(shift=math.sin, scale=0.5)
    fn = inline_call(_caller_with_namespace, {"_helper": _helper}, bind=("ns", ns))
    assert "shift" not in fn.__code__.co_names and "scale" not in fn.__code__.co_names  # no lookups left
    assert fn.__globals__["_bound_ns_shift"] is math.sin and fn.__globals__["_bound_ns_scale"] == 0.5
    for p in (0.1, -2.0, 3.5):
        assert fn(p, ns) == _caller_with_namespace(p, ns)


def test_scalar_step_with_phase_is_the_generic_one():
    # ECC_SCALAR.step_with_phase (the single env's reference step) is eccentric_step_with_phase with
    # eccentric_step and orbit_phase inlined: the same results, bit for bit, noise included
    from lorentz_gym.eccentric import EccentricState, eccentric_step_with_phase

    assert ECC_SCALAR.step_with_phase is not eccentric_step_with_phase
    consts = EccentricConfig.from_kwargs(eccentricity=0.1, obs_noise=0.02).consts()
    w0 = consts.step.omega0
    rng = np.random.default_rng(5)
    for th, w, target, nu, alpha, n1, n2 in rng.uniform(
        [0, -3 * w0, 0, 0, -3, -0.05, -0.05], [2 * math.pi, 3 * w0, 2 * math.pi, 2 * math.pi, 3, 0.05, 0.05], (100, 7)
    ):
        state = EccentricState(th, w, target, 0.3, nu)
        want = eccentric_step_with_phase(state, alpha, consts, ECC_SCALAR, n1, n2)
        assert ECC_SCALAR.step_with_phase(state, alpha, consts, ECC_SCALAR, n1, n2) == want
