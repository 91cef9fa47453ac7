"""A training-start curriculum: oversample near-rest starts at a stable attitude during TRAINING only.

Why (round 6's diagnosis, agents/README.md): the continuous PPO agents fail the same curve-draw
episodes in nearly every run, starts near rest by theta = 0 or pi (|theta_dot| well below omega0)
with a far target. Rolled out, the shipped agent does not capture them late: it never pumps. Its
deterministic charge stays at |alpha| <= 0.5 alpha_max, the swing never grows and the distance
stays at 1.2-2.8 rad for all 400 steps, where energy-switching (bang-bang) captures in 85-158
steps. Under the env's own start distribution (theta uniform, theta_dot uniform in
[-2 omega0, 2 omega0]) such low-energy starts are a few per cent of the episodes, too rare for the
agent to learn the long pumping from them.

:class:`RestStartCurriculum` is an SB3 ``VecEnvWrapper``: at every reset it re-resets a fraction of
the envs that just started an episode through the env's public reset options (``theta``,
``theta_dot``; the target stays the env's own uniform draw), with theta uniform within
``max_angle`` rad of 0 or pi (each with probability 1/2) and theta_dot uniform in
``[-max_rate, max_rate] * omega0``. The env, its reset distribution and every evaluation (model
selection, held-out, learning curves) are unchanged; only the training episodes' mixture is.

Round 6b adds a target curriculum for the second failure class: targets at theta* ~ 0 or pi,
approached slowly and left hovering 0.06-0.2 rad away, just outside the 0.05 rad tolerance. There
the control torque -alpha R sin(theta) vanishes with sin(theta*) ~ 0, so holding within 0.05 rad
takes a sustained, well-timed charge, learned only from the last part of the episodes that have
such a target (under the env's uniform target, about 6 % lie within 0.1 rad of 0 or pi). With
``target_fraction`` > 0 each new training episode, independently of the rest start, gets with that
probability a target uniform within ``target_window`` rad of 0 or pi (each with probability 1/2),
through the env's public ``target`` reset option; its start is the rest start if it was drawn one,
else the env's own draw. With ``target_fraction = 0`` (the default) the wrapper draws exactly what
it drew before (same generator calls), so cZ's runs are unchanged.

Round 8 adds two start classes that the standard suite's hard cases hold and the training mixture held
too rarely (agents/README.md, "Round 8": the fast starts are in the discrete PPO recipe; the tiny starts
did not teach the near-rest class and are in no recipe):

* ``tiny_fraction`` > 0: that fraction of the rest starts is scaled down by a factor drawn log-uniformly
  in [``tiny_min_scale``, 1] (default 0.01; angle offset and rate alike), so starts within 0.01 rad and
  0.01 omega0 of rest, where only the destabilizing charge (alpha < -2 near 0, > 2 near pi) lets the
  swing grow, are no longer 0.07 % of the rest starts (default window) but about a third of the scaled
  ones.
* ``fast_fraction`` > 0: the probability that a new episode without a rest start starts spinning
  instead: theta uniform in [0, 2pi), |theta_dot| uniform in [``fast_min_rate``, ``fast_max_rate``]
  omega0 (default 2 to 5.5, above the env's own +-2 omega0 draw and below its tumbling limit of 6), either
  sign. The env's own draw never starts faster than 2 omega0; the suite's fast spins start at 3.5-5.5.

Both default to 0; with both at 0 the wrapper draws exactly what it drew before (same generator calls).

Configured in a Zoo-format YAML entry with the Zoo's ``vec_env_wrapper`` key::

    vec_env_wrapper:
      - agents.curriculum.RestStartCurriculum:
          fraction: 0.25
          target_fraction: 0.2   # optional, default 0
          target_window: 0.1     # rad, optional
          fast_fraction: 0.15    # optional, default 0 (fast_min_rate, fast_max_rate: omega0, optional)
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from agents.actions import ActionScale, check_action_scale
from agents.features import PolePhaseFeatures
from agents.randomization import ActuatorGainRandomization
from agents.shaping import EscapeShaping
from agents.time_to_go import TimeToGoShaping
from lorentz_gym.validate import finite_real

__all__ = [
    "WRAPPERS",
    "WRAPPER_ARGUMENTS",
    "RestStartCurriculum",
    "action_scale",
    "apply_wrapper",
    "observation_features",
    "wrapper_spec",
    "wrapper_specs",
]


class RestStartCurriculum(VecEnvWrapper):
    """Re-reset a fraction of new training episodes to a near-rest start at theta = 0 or pi.

    ``fraction`` in [0, 1]: probability that a new episode (at :meth:`reset` and at every
    SAME_STEP autoreset) becomes a near-rest start; ``max_angle`` (rad, in (0, pi/2]): half-width
    of the theta window about 0 and pi; ``max_rate`` (in units of omega0, in [0, 2]): half-width
    of the theta_dot window; ``omega0`` (rad/s): the orbit rate (default: the env's
    ``config.omega0`` read through ``get_attr``); ``seed``: the wrapper's own generator (the
    trainer passes the training seed). ``n_rest_starts`` counts the episodes it re-reset to rest.
    ``target_fraction`` in [0, 1]: probability that a new episode gets a target within
    ``target_window`` rad (in (0, pi/2]) of 0 or pi; ``n_pole_targets`` counts them.
    ``tiny_fraction`` in [0, 1]: probability that a rest start is scaled by a log-uniform factor in
    [``tiny_min_scale``, 1], ``tiny_min_scale`` in (0, 1] (``n_tiny_starts`` counts them).
    ``fast_fraction`` in [0, 1]: probability that a new episode without a rest start starts
    spinning at |theta_dot| uniform in [``fast_min_rate``, ``fast_max_rate``] omega0 (0 < min <=
    max < the env's ``max_rate``), theta uniform (``n_fast_starts`` counts them).
    """

    def __init__(
        self,
        venv: VecEnv,
        fraction: float = 0.25,
        max_angle: float = 0.35,
        max_rate: float = 0.4,
        omega0: float | None = None,
        seed: int | None = None,
        target_fraction: float = 0.0,
        target_window: float = 0.1,
        tiny_fraction: float = 0.0,
        tiny_min_scale: float = 0.01,
        fast_fraction: float = 0.0,
        fast_min_rate: float = 2.0,
        fast_max_rate: float = 5.5,
    ) -> None:
        super().__init__(venv)
        self.fraction = finite_real("fraction", fraction, low=0.0, high=1.0)
        self.max_angle = finite_real("max_angle", max_angle, low=0.0, high=math.pi / 2, low_open=True, unit="rad")
        self.max_rate = finite_real("max_rate", max_rate, low=0.0, high=2.0, unit="omega0")
        if omega0 is None:
            omega0 = float(venv.get_attr("config", [0])[0].omega0)
        self.omega0 = finite_real("omega0", omega0, low=0.0, low_open=True, unit="rad/s")
        self.target_fraction = finite_real("target_fraction", target_fraction, low=0.0, high=1.0)
        self.target_window = finite_real(
            "target_window", target_window, low=0.0, high=math.pi / 2, low_open=True, unit="rad"
        )
        self.tiny_fraction = finite_real("tiny_fraction", tiny_fraction, low=0.0, high=1.0)
        self.tiny_min_scale = finite_real("tiny_min_scale", tiny_min_scale, low=0.0, high=1.0, low_open=True)
        self.fast_fraction = finite_real("fast_fraction", fast_fraction, low=0.0, high=1.0)
        tumble = float(venv.get_attr("config", [0])[0].max_rate)
        self.fast_max_rate = finite_real(
            "fast_max_rate", fast_max_rate, low=0.0, high=tumble, low_open=True, high_open=True, unit="omega0"
        )
        self.fast_min_rate = finite_real(
            "fast_min_rate", fast_min_rate, low=0.0, high=self.fast_max_rate, low_open=True, unit="omega0"
        )
        self.rng = np.random.default_rng(seed)
        self.n_rest_starts = 0
        self.n_pole_targets = 0
        self.n_tiny_starts = 0
        self.n_fast_starts = 0

    def draw(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` near-rest starts: (theta rad, theta_dot rad/s)."""
        pole = np.where(self.rng.random(n) < 0.5, 0.0, math.pi)
        offset = self.rng.uniform(-self.max_angle, self.max_angle, n)
        rate = self.rng.uniform(-self.max_rate, self.max_rate, n) * self.omega0
        if self.tiny_fraction > 0.0:
            tiny = self.rng.random(n) < self.tiny_fraction
            scale = np.where(tiny, self.tiny_min_scale ** self.rng.random(n), 1.0)
            offset, rate = offset * scale, rate * scale
            self.n_tiny_starts += int(tiny.sum())
        return np.mod(pole + offset, 2.0 * math.pi), rate

    def draw_fast(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` spinning starts: (theta rad uniform in [0, 2pi), theta_dot rad/s of either sign)."""
        theta = self.rng.uniform(0.0, 2.0 * math.pi, n)
        sign = np.where(self.rng.random(n) < 0.5, -1.0, 1.0)
        rate = sign * self.rng.uniform(self.fast_min_rate, self.fast_max_rate, n) * self.omega0
        return theta, rate

    def draw_targets(self, n: int) -> np.ndarray:
        """``n`` targets (rad, in [0, 2pi)) uniform within ``target_window`` of 0 or pi."""
        pole = np.where(self.rng.random(n) < 0.5, 0.0, math.pi)
        return np.mod(pole + self.rng.uniform(-self.target_window, self.target_window, n), 2.0 * math.pi)

    def _rerest(self, obs: np.ndarray, new_episode: np.ndarray) -> np.ndarray:
        """Re-reset the envs in ``new_episode`` that draw a rest start or a pole target; new obs into ``obs``."""
        idx = np.flatnonzero(new_episode)
        if idx.size == 0 or (self.fraction <= 0.0 and self.target_fraction <= 0.0 and self.fast_fraction <= 0.0):
            return obs
        rest = self.rng.random(idx.size) < self.fraction
        options: dict[int, dict[str, float]] = {}
        if rest.any():
            theta, rate = self.draw(int(rest.sum()))
            for i, th, w in zip(idx[rest].tolist(), theta.tolist(), rate.tolist(), strict=True):
                options[i] = {"theta": th, "theta_dot": w}
        if self.target_fraction > 0.0:
            pole = self.rng.random(idx.size) < self.target_fraction
            if pole.any():
                for i, t in zip(idx[pole].tolist(), self.draw_targets(int(pole.sum())).tolist(), strict=True):
                    options.setdefault(i, {})["target"] = t
                self.n_pole_targets += int(pole.sum())
        if self.fast_fraction > 0.0:
            fast = (self.rng.random(idx.size) < self.fast_fraction) & ~rest
            if fast.any():
                theta, rate = self.draw_fast(int(fast.sum()))
                for i, th, w in zip(idx[fast].tolist(), theta.tolist(), rate.tolist(), strict=True):
                    options.setdefault(i, {}).update(theta=th, theta_dot=w)
                self.n_fast_starts += int(fast.sum())
        if not options:
            return obs
        obs = np.array(obs, copy=True)
        for i in sorted(options):
            (first,) = self.venv.env_method("reset", indices=[i], options=options[i])
            obs[i] = first[0] if isinstance(first, tuple) else first  # gym envs return (obs, info)
        self.n_rest_starts += int(rest.sum())
        return obs

    def reset(self) -> VecEnvObs:
        """Reset every env, then re-reset a fraction of them to near-rest starts (and pole targets)."""
        obs = self.venv.reset()
        return self._rerest(np.asarray(obs), np.ones(self.num_envs, dtype=bool))

    def step_wait(self) -> VecEnvStepReturn:
        """Step; of the envs that ended (and were auto-reset), re-reset a fraction to near-rest starts."""
        obs, rewards, dones, infos = self.venv.step_wait()
        return self._rerest(np.asarray(obs), np.asarray(dones, dtype=bool)), rewards, dones, infos


#: the ``vec_env_wrapper`` classes a hyperparameter file may name (nothing else is imported)
WRAPPERS: dict[str, type[VecEnvWrapper]] = {
    "agents.actions.ActionScale": ActionScale,
    "agents.randomization.ActuatorGainRandomization": ActuatorGainRandomization,
    "agents.curriculum.RestStartCurriculum": RestStartCurriculum,
    "agents.shaping.EscapeShaping": EscapeShaping,
    "agents.features.PolePhaseFeatures": PolePhaseFeatures,
    "agents.time_to_go.TimeToGoShaping": TimeToGoShaping,
}
#: constructor arguments a file may not give: the VecEnv, ``seed`` (the trainer's), ``gamma`` (the
#: algorithm's) and ``omega0`` (the env's own)
_NOT_FROM_FILE = frozenset({"self", "venv", "seed", "gamma", "omega0"})
#: the arguments each wrapper takes from the file: its constructor's, less :data:`_NOT_FROM_FILE`
WRAPPER_ARGUMENTS: dict[str, frozenset[str]] = {
    name: frozenset(inspect.signature(cls.__init__).parameters) - _NOT_FROM_FILE for name, cls in WRAPPERS.items()
}

WrapperSpec = tuple[str, dict[str, Any]]


def wrapper_spec(value: Any) -> WrapperSpec:
    """(class path, kwargs) from one Zoo ``vec_env_wrapper`` entry: a name, or a one-item list/dict name -> kwargs."""
    if isinstance(value, list):
        if len(value) != 1:
            raise ValueError(f"vec_env_wrapper: one wrapper per entry, got {len(value)}")
        value = value[0]
    if isinstance(value, str):
        name, kwargs = value, {}
    elif isinstance(value, dict) and len(value) == 1:
        ((name, kwargs),) = value.items()
        kwargs = dict(kwargs or {})
    else:
        raise ValueError(f"vec_env_wrapper must be a class name or {{name: kwargs}}, got {value!r}")
    if name not in WRAPPERS:
        raise ValueError(f"vec_env_wrapper must be one of {sorted(WRAPPERS)}, got {name!r}")
    allowed = WRAPPER_ARGUMENTS[name]
    unknown = set(kwargs) - allowed
    if unknown:
        raise ValueError(f"vec_env_wrapper {name}: unknown argument(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
    return name, kwargs


def wrapper_specs(value: Any) -> tuple[WrapperSpec, ...]:
    """The Zoo ``vec_env_wrapper`` value as a tuple of (class path, kwargs), innermost first.

    A name, a ``{name: kwargs}`` or a list of them; each class at most once, and
    a reward shaping (``agents.shaping.EscapeShaping``, ``agents.time_to_go.TimeToGoShaping``: at most one) last
    (it must see the observations a start curriculum re-reset),
    ``agents.features.PolePhaseFeatures`` after ``agents.curriculum.RestStartCurriculum`` (whose
    re-reset observations it must extend).
    """
    items = value if isinstance(value, list) else [value]
    if not items:
        raise ValueError("vec_env_wrapper: an empty list; leave the key out for no wrapper")
    specs = tuple(wrapper_spec(item) for item in items)
    names = [name for name, _ in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"vec_env_wrapper: each wrapper at most once, got {names}")
    for name in names[:-1]:
        if getattr(WRAPPERS[name], "reward_shaping", False):
            raise ValueError(f"vec_env_wrapper: {name} (a reward shaping) must be the last wrapper")
    curriculum, features = "agents.curriculum.RestStartCurriculum", "agents.features.PolePhaseFeatures"
    if curriculum in names and features in names and names.index(features) < names.index(curriculum):
        raise ValueError(f"vec_env_wrapper: {features} must come after {curriculum}")
    return specs


def observation_features(spec: WrapperSpec | tuple[WrapperSpec, ...] | None) -> str | None:
    """The policy input feature set (:data:`agents.features.FEATURE_SETS`) that the wrappers of ``spec``
    append to the env's observation, or None: what every evaluation and the shipped policy must apply too."""
    if spec is None:
        return None
    specs = (spec,) if isinstance(spec[0], str) else spec
    found = [getattr(WRAPPERS[name], "feature_set", None) for name, _ in specs]
    found = [f for f in found if f is not None]
    return found[0] if found else None


def action_scale(spec: WrapperSpec | tuple[WrapperSpec, ...] | None) -> float | None:
    """The policy output scale (:mod:`agents.actions`) that an ``agents.actions.ActionScale`` entry of
    ``spec`` gives, checked, or None: what every evaluation and the shipped policy must apply too."""
    if spec is None:
        return None
    specs = (spec,) if isinstance(spec[0], str) else spec
    found = [kwargs for name, kwargs in specs if WRAPPERS[name] is ActionScale]  # at most one (wrapper_specs)
    if not found:
        return None
    default = inspect.signature(ActionScale.__init__).parameters["scale"].default
    return check_action_scale(found[0].get("scale", default), "ActionScale scale")


def apply_wrapper(
    venv: VecEnv,
    spec: WrapperSpec | tuple[WrapperSpec, ...] | None,
    seed: int | None,
    gamma: float | None = None,
) -> tuple[VecEnv, str]:
    """Wrap ``venv`` as a hyperparameter file's ``vec_env_wrapper`` says (``spec``: one spec from
    :func:`wrapper_spec` or a tuple of them from :func:`wrapper_specs`, innermost first; None:
    unchanged), each wrapper's generator seeded with ``seed``, ``gamma`` (the algorithm's discount)
    passed to the wrappers that need it; returns (venv, a description for the manifest: "" when
    unwrapped). Used by the trainer and by the throughput benchmark alike."""
    if spec is None:
        return venv, ""
    specs = (spec,) if isinstance(spec[0], str) else spec
    described = []
    for name, kwargs in specs:
        cls = WRAPPERS[name]
        extra: dict[str, Any] = {}
        if "gamma" in inspect.signature(cls.__init__).parameters:
            if gamma is None:
                raise ValueError(f"vec_env_wrapper {name} needs the algorithm's gamma")
            extra["gamma"] = float(gamma)
        venv = cls(venv, seed=seed, **kwargs, **extra)
        described.append(f"{name}({', '.join(f'{k}={v}' for k, v in kwargs.items())})")
    return venv, " + ".join(described)
