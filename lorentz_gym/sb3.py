"""Stable-Baselines3 ``VecEnv`` over the native vector env (SB3 is imported only here).

``lorentz_gym.make_sb3_vec_env(n_envs, seed=None, **env_kwargs)`` gives SB3 a
natively batched env: one physics step for all ``n_envs`` instead of a Python
loop over single envs (``DummyVecEnv``). It follows SB3's VecEnv contract, i.e.
SAME_STEP autoreset: when an env ends, ``dones[i]`` is True, the returned
observation is already the first one of its next episode, and
``infos[i]["terminal_observation"]`` holds the last one of the ended episode;
``infos[i]["TimeLimit.truncated"]`` is ``truncated and not terminated`` (as
``DummyVecEnv`` sets it). ``infos[i]`` also carries the single env's info keys
(``theta``, ..., ``is_success``) as Python floats/bools. Works with
``VecMonitor``, ``VecNormalize`` and the SB3 algorithms directly.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn

from lorentz_gym.vector import INFO_KEYS, LorentzPendulumVectorEnv

__all__ = ["LorentzSB3VecEnv", "make_sb3_vec_env"]

#: Attributes of the vector env that hold one value per sub-env; ``get_attr`` /
#: ``set_attr`` index them, every other attribute is shared by all sub-envs.
PER_ENV_ATTRS = ("theta", "theta_dot", "target", "alpha", "time", "elapsed_steps")
#: Names ``get_attr`` maps to the single-env view of the vector env.
_SINGLE_VIEW = {"observation_space": "single_observation_space", "action_space": "single_action_space"}


def _row_maker(keys: tuple[str, ...]) -> Callable[..., dict[str, Any]]:
    """A function of ``len(keys)`` positional values that returns ``{keys[0]: value0, ...}``.

    It is a dict display compiled once for the keys (as ``collections.namedtuple`` compiles its
    ``__new__``): it builds a row without the per-row ``zip`` and keyword handling of
    ``dict(zip(keys, values))``, and the per-env rows are a large part of the adapter's step at
    hundreds of envs. The keys are the adapter's own constants, never user input.
    """
    if not all(isinstance(k, str) for k in keys):
        raise ValueError(f"info keys must be strings, got {keys!r}")
    params = ", ".join(f"v{i}" for i in range(len(keys)))
    display = ", ".join(f"{k!r}: v{i}" for i, k in enumerate(keys))
    return eval(f"lambda {params}: {{{display}}}")  # noqa: S307


class LorentzSB3VecEnv(VecEnv):
    """An SB3 ``VecEnv`` over a :class:`~lorentz_gym.vector.LorentzPendulumVectorEnv` (see the module docstring).

    The sub-envs are not separate objects: ``get_attr`` returns, per index, the element of a
    per-env state array (:data:`PER_ENV_ATTRS`) or the shared attribute of the vector env
    (``observation_space`` / ``action_space`` are the single-env spaces); ``set_attr`` writes
    per-env elements or the shared attribute; ``env_method`` calls a method of the vector
    env once and returns its result for each index (``"reset"`` resets just those envs and
    returns their observations); ``env_is_wrapped`` is False (no gym wrappers inside).
    """

    #: The per-env info keys of the vector env, in its order (a subclass over another vector env sets its own).
    info_keys: tuple[str, ...] = INFO_KEYS

    def __init__(self, venv: LorentzPendulumVectorEnv) -> None:
        if not isinstance(venv.unwrapped, LorentzPendulumVectorEnv):
            raise ValueError(f"venv must be a LorentzPendulumVectorEnv, got {type(venv).__name__}")
        self.venv = venv.unwrapped
        super().__init__(venv.num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self.metadata = {**self.venv.metadata, **self.metadata}
        self._actions: np.ndarray | None = None
        self._needs_reset = True
        self._reset_row = _row_maker(self.info_keys)
        self._step_row = _row_maker((*self.info_keys, "TimeLimit.truncated"))

    # -- core API ------------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        """Reset every env (with the seeds from :meth:`seed` / options from ``set_options``, used once)."""
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = None if not any(self._options) else [o or None for o in self._options]
        obs, info = self.venv.reset(seed=seeds, options=options)
        self.reset_infos = self._info_list(info)
        self._reset_seeds()
        self._reset_options()
        self._needs_reset = False
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions (one per env) for :meth:`step_wait`."""
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step all envs; ended envs are reset at once (SAME_STEP)."""
        if self._needs_reset:
            raise RuntimeError("call reset() before step() on LorentzSB3VecEnv")
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos = self._info_list(info, time_limit=truncated & ~terminated)
        if dones.any():
            done_idx = np.flatnonzero(dones)
            for i in done_idx.tolist():
                infos[i]["terminal_observation"] = obs[i].copy()
            new_obs, reset_info = self.venv.reset(options={"reset_mask": dones})
            reset_list = self._info_list(reset_info)
            for i in done_idx.tolist():
                self.reset_infos[i] = reset_list[i]
            obs = new_obs
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the vector env."""
        self.venv.close()

    def _info_list(self, info: dict[str, Any], time_limit: np.ndarray | None = None) -> list[dict[str, Any]]:
        """The vector info dict as one dict of Python scalars per env (only the envs its masks mark).

        ``time_limit`` (bool per env), when given, becomes each row's ``"TimeLimit.truncated"``.
        """
        cols = [info[k].tolist() for k in self.info_keys]
        if time_limit is None:
            rows = list(map(self._reset_row, *cols))
        else:
            rows = list(map(self._step_row, *cols, time_limit.tolist()))
        mask = info["_" + self.info_keys[0]]
        if not mask.all():
            rows = [row if m else {} for row, m in zip(rows, mask.tolist(), strict=True)]
        return rows

    # -- attributes and methods ----------------------------------------------------------------
    def _indices(self, indices: VecEnvIndices) -> list[int]:
        return list(self._get_indices(indices))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Per env: an element of a per-env state array, or the shared attribute."""
        idx = self._indices(indices)
        if attr_name in PER_ENV_ATTRS:
            arr = getattr(self.venv, attr_name)
            return [arr[i].item() for i in idx]
        if attr_name == "np_random":
            rngs = self.venv.np_random
            return [rngs[i] for i in idx]
        value = getattr(self.venv, _SINGLE_VIEW.get(attr_name, attr_name))
        return [value for _ in idx]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set a per-env state element (for the given envs) or the shared attribute."""
        idx = self._indices(indices)
        if attr_name in PER_ENV_ATTRS:
            getattr(self.venv, attr_name)[idx] = value
        else:
            setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any):
        """Call a method of the vector env; ``"reset"`` resets only the given envs (returns their obs)."""
        idx = self._indices(indices)
        if method_name == "reset":
            mask = np.zeros(self.num_envs, dtype=np.bool_)
            mask[idx] = True
            options = dict(method_kwargs.pop("options", None) or {})
            options["reset_mask"] = mask
            obs, _ = self.venv.reset(options=options, **method_kwargs)
            return [obs[i] for i in idx]
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in idx]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """Always False: the sub-envs are rows of one vector env, with no gym wrappers."""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """One rgb_array frame per env (needs render_mode="rgb_array")."""
        if self.render_mode != "rgb_array":
            return [None for _ in range(self.num_envs)]
        return list(self.venv.render())


def make_sb3_vec_env(n_envs: int, seed: int | None = None, **env_kwargs: Any) -> LorentzSB3VecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` LorentzPendulum-v0 envs, natively batched.

    ``env_kwargs`` are the single env's keyword arguments plus the vector env's
    (``max_episode_steps``, default 400 as registered; ``render_mode``; ``backend``).
    With ``seed``, sub-env ``i`` starts from ``seed + i`` at the first ``reset()``
    (as SB3's ``make_vec_env(..., seed=seed)`` does).
    """
    import lorentz_gym  # noqa: F401  (registers the env)

    if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
        raise ValueError(f"n_envs must be an integer >= 1, got {n_envs!r}")
    venv = gym.make_vec("LorentzPendulum-v0", num_envs=int(n_envs), **env_kwargs)
    env = LorentzSB3VecEnv(venv)
    if seed is not None:
        env.seed(seed)
    return env
