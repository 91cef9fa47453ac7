"""RL Baselines3 Zoo-format hyperparameter files: read an entry and turn it into SB3 arguments.

One YAML per algorithm, ``agents/hyperparams/<algo>.yml``, keyed by env id as the Zoo expects:
``LorentzPendulum-v0`` (continuous actions) and ``LorentzPendulumDiscrete-v0`` (the same env with
``action_type="discrete"``; ``import lorentz_gym`` registers both). The Zoo's conventions are
kept: ``n_envs``, ``n_timesteps``, ``policy``, ``normalize`` (bool or a VecNormalize kwargs dict
string), ``policy_kwargs`` (a ``dict(...)`` string with ``nn`` and SB3's ``RMSpropTFLike`` in scope, as
in the Zoo: ``optimizer_class=RMSpropTFLike`` is SB3's advice for a stabler A2C; and
:class:`agents.activations.FastTanh`, ``tanh`` by numpy's faster CPU kernel), ``lin_X`` linear
schedules, ``noise_type``/``noise_std`` (action noise of the off-policy algorithms), ``train_freq``
as an int or ``[n, "step"|"episode"]``; every other key goes to the algorithm's constructor.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lorentz_gym import DISCRETE_ENV_ID, ENV_ID

__all__ = [
    "ENV_IDS",
    "HYPERPARAMS_DIR",
    "MAX_TORCH_THREADS",
    "activation_name",
    "check_torch_threads",
    "hyperparams_path",
    "load_hyperparams",
    "parse_override",
    "prepare_hyperparams",
]

#: action_type -> the env id that keys its entry in a hyperparameter file
ENV_IDS = {"continuous": ENV_ID, "discrete": DISCRETE_ENV_ID}
HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
_UNSUPPORTED = ("env_wrapper", "frame_stack", "callback")


def hyperparams_path(algo: str) -> Path:
    """The shipped hyperparameter file of ``algo`` (``agents/hyperparams/<algo>.yml``)."""
    return HYPERPARAMS_DIR / f"{algo}.yml"


def load_hyperparams(algo: str, action_type: str, path: str | Path | None = None) -> dict[str, Any]:
    """The raw Zoo-format entry for ``action_type`` from ``path`` (default: the algorithm's shipped file)."""
    import yaml

    from agents.learned import check_algo_action_type

    check_algo_action_type(algo, action_type)
    path = Path(path) if path is not None else hyperparams_path(algo)
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ValueError(f"hyperparams {path}: unreadable ({exc})") from exc
    key = ENV_IDS[action_type]
    if not isinstance(data, dict) or key not in data or not isinstance(data[key], dict):
        keys = sorted(data) if isinstance(data, dict) else []
        raise ValueError(f"hyperparams {path}: no entry {key!r} (keys: {keys})")
    return dict(data[key])


#: allowed values of the numeric SB3 hyperparameters agents.train checks before any work (key: kind, low,
#: high, low included, high included); a value outside fails with the key and the range instead of
#: training on nonsense (gamma 1.5) or failing inside SB3 (batch_size 0)
RANGES: dict[str, tuple[type, float, float, bool, bool]] = {
    "gamma": (float, 0.0, 1.0, False, True),
    "gae_lambda": (float, 0.0, 1.0, True, True),
    "ent_coef": (float, 0.0, math.inf, True, False),
    "vf_coef": (float, 0.0, math.inf, True, False),
    "max_grad_norm": (float, 0.0, math.inf, False, False),
    "tau": (float, 0.0, 1.0, False, True),
    "exploration_fraction": (float, 0.0, 1.0, True, True),
    "exploration_initial_eps": (float, 0.0, 1.0, True, True),
    "exploration_final_eps": (float, 0.0, 1.0, True, True),
    "target_policy_noise": (float, 0.0, math.inf, True, False),
    "target_noise_clip": (float, 0.0, math.inf, True, False),
    "n_steps": (int, 1, math.inf, True, False),
    "batch_size": (int, 2, math.inf, True, False),
    "n_epochs": (int, 1, math.inf, True, False),
    "buffer_size": (int, 1, math.inf, True, False),
    "learning_starts": (int, 0, math.inf, True, False),
    "target_update_interval": (int, 1, math.inf, True, False),
    "policy_delay": (int, 1, math.inf, True, False),
}


def check_ranges(hp: dict[str, Any]) -> None:
    """``ValueError`` naming the hyperparameter and its allowed range for a value of :data:`RANGES` outside
    it (strings such as SAC's ``ent_coef: auto`` are SB3's to read); ``gradient_steps`` is >= 1 or -1."""
    for key, (kind, low, high, low_in, high_in) in RANGES.items():
        value = hp.get(key)
        if value is None or isinstance(value, str):
            continue
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if ok and kind is int:
            ok = float(value).is_integer()
        if ok:
            v = float(value)
            ok = (v > low or (low_in and v == low)) and (v < high or (high_in and v == high))
        if not ok:
            lo, hi = ("[" if low_in else "(") + f"{low:g}", f"{high:g}" + ("]" if high_in else ")")
            what = "an integer" if kind is int else "a number"
            raise ValueError(f"hyperparameter {key} must be {what} in {lo}, {hi}, got {value!r}")
    steps = hp.get("gradient_steps")
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int) or not (steps >= 1 or steps == -1)):
        raise ValueError(f"hyperparameter gradient_steps must be an integer >= 1 or -1, got {steps!r}")


def _schedule(value: Any, key: str) -> Any:
    """Zoo convention: ``lin_X`` is a linear schedule from X to 0; numbers stay constant."""
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise ValueError(f"hyperparameter {key} must be a number or 'lin_<float>', got {value!r}")
        initial = float(value[4:])
        if not initial > 0 or not math.isfinite(initial):
            raise ValueError(f"hyperparameter {key} must be positive, got {value!r}")

        def linear(progress_remaining: float) -> float:
            return progress_remaining * initial

        return linear
    value = float(value)
    if not value > 0 or not math.isfinite(value):
        raise ValueError(f"hyperparameter {key} must be positive, got {value!r}")
    return value


def eval_kwargs(text: str, key: str) -> dict[str, Any]:
    """Evaluate a Zoo ``policy_kwargs`` / ``normalize`` string (only ``dict``, ``nn``, ``RMSpropTFLike``,
    ``FastTanh`` and literals in scope)."""
    from torch import nn

    scope: dict[str, Any] = {"dict": dict, "nn": nn, "True": True, "False": False}
    if "RMSpropTFLike" in text:  # SB3 only where it is asked for
        from stable_baselines3.common.sb2_compat.rmsprop_tf_like import RMSpropTFLike

        scope["RMSpropTFLike"] = RMSpropTFLike
    if "FastTanh" in text:
        from agents.activations import FastTanh

        scope["FastTanh"] = FastTanh
    try:
        value = eval(text, {"__builtins__": {}}, scope)  # noqa: S307
    except Exception as exc:  # noqa: BLE001 - any error in the user's expression
        raise ValueError(f"hyperparameter {key}: cannot evaluate {text!r} ({exc})") from exc
    if not isinstance(value, dict):
        raise ValueError(f"hyperparameter {key}: expected a dict expression, got {text!r}")
    return value


def activation_name(policy_kwargs: dict[str, Any] | None, algo: str) -> str:
    """``"tanh"`` or ``"relu"``: the MLP activation ``policy_kwargs`` selects (SB3's default otherwise).

    :class:`agents.activations.FastTanh` is ``"tanh"``: the same function by another kernel.
    """
    from agents.learned import ACTIVATION_ALIASES, DEFAULT_ACTIVATION

    fn = (policy_kwargs or {}).get("activation_fn")
    if fn is None:
        return DEFAULT_ACTIVATION[algo]
    name = getattr(fn, "__name__", str(fn)).lower()
    name = ACTIVATION_ALIASES.get(name, name)
    if name not in ("tanh", "relu"):
        raise ValueError(f"policy_kwargs activation_fn must be nn.Tanh, nn.ReLU or FastTanh, got {name!r}")
    return name


#: the largest torch thread count a recipe or ``lorentz-gym train --torch-threads`` may ask for
MAX_TORCH_THREADS = 256


def check_torch_threads(torch_threads: Any, name: str = "torch_threads") -> int:
    """``torch_threads`` checked: an integer in [1, :data:`MAX_TORCH_THREADS`] (``ValueError`` naming ``name``, the
    parameter as its user wrote it, and the range otherwise)."""
    if isinstance(torch_threads, bool) or not isinstance(torch_threads, numbers.Integral):
        raise ValueError(f"{name} must be an integer in [1, {MAX_TORCH_THREADS}], got {torch_threads!r}")
    if not 1 <= torch_threads <= MAX_TORCH_THREADS:
        raise ValueError(f"{name} must be in [1, {MAX_TORCH_THREADS}], got {torch_threads}")
    return int(torch_threads)


def prepare_hyperparams(
    raw: dict[str, Any], algo: str = "ppo", n_actions: int = 1
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split a Zoo entry into (run settings, algorithm keyword arguments) like the Zoo does.

    Run settings: ``n_envs``, ``n_timesteps``, ``normalize`` (None or VecNormalize kwargs),
    ``policy``, ``vec_env_wrapper`` (None or a tuple of (class path, kwargs), innermost first: the Zoo's key, limited to
    :data:`agents.curriculum.WRAPPERS`), ``torch_threads`` (None or the torch threads the recipe trains on, an
    integer in [1, :data:`MAX_TORCH_THREADS`]; not a Zoo key: :func:`agents.train.training_torch_threads`),
    ``imitation`` (None or :class:`agents.imitation.ImitationSettings`: DP demonstrations; not a Zoo key).
    ``n_actions`` sizes the action noise of TD3/SAC.
    """
    import numpy as np

    hp = dict(raw)
    for unsupported in _UNSUPPORTED:
        if unsupported in hp:
            raise ValueError(f"hyperparameter {unsupported!r} is not supported by agents.train")
    if "n_timesteps" not in hp:
        raise ValueError("hyperparameters need 'n_timesteps'")
    settings: dict[str, Any] = {
        "n_envs": int(hp.pop("n_envs", 1)),
        "n_timesteps": int(float(hp.pop("n_timesteps"))),
        "policy": hp.pop("policy", "MlpPolicy"),
    }
    if settings["n_envs"] < 1 or settings["n_timesteps"] < 1:
        raise ValueError(f"n_envs and n_timesteps must be >= 1, got {settings['n_envs']}, {settings['n_timesteps']}")
    normalize = hp.pop("normalize", False)
    if isinstance(normalize, str):
        normalize = eval_kwargs(normalize, "normalize")
    elif normalize is True:
        normalize = {}
    elif normalize is False or normalize is None:
        normalize = None
    if normalize is not None and "gamma" in hp:
        normalize.setdefault("gamma", float(hp["gamma"]))
    settings["normalize"] = normalize
    wrapper = hp.pop("vec_env_wrapper", None)
    if wrapper is not None:
        from agents.curriculum import wrapper_specs

        wrapper = wrapper_specs(wrapper)
    settings["vec_env_wrapper"] = wrapper
    threads = hp.pop("torch_threads", None)
    if threads is not None:
        threads = check_torch_threads(threads, "torch_threads (YAML or --hp)")
    settings["torch_threads"] = threads
    imitation = hp.pop("imitation", None)
    if imitation is not None:
        from agents.imitation import ImitationSettings

        imitation = ImitationSettings.from_mapping(imitation)
    settings["imitation"] = imitation
    check_ranges(hp)
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            hp[key] = _schedule(hp[key], key)
    if isinstance(hp.get("policy_kwargs"), str):
        hp["policy_kwargs"] = eval_kwargs(hp["policy_kwargs"], "policy_kwargs")
    if "train_freq" in hp and isinstance(hp["train_freq"], list):
        n, unit = hp["train_freq"]
        hp["train_freq"] = (int(n), str(unit))
    noise_type = hp.pop("noise_type", None)
    noise_std = float(hp.pop("noise_std", 0.1))
    if noise_type is not None:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        cls: Callable[..., Any]
        if noise_type == "normal":
            cls = NormalActionNoise
        elif noise_type == "ornstein-uhlenbeck":
            cls = OrnsteinUhlenbeckActionNoise
        else:
            raise ValueError(f"noise_type must be 'normal' or 'ornstein-uhlenbeck', got {noise_type!r}")
        hp["action_noise"] = cls(mean=np.zeros(n_actions), sigma=noise_std * np.ones(n_actions))
    return settings, hp


def parse_override(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` (YAML value) from ``--hp``."""
    import yaml

    if "=" not in text:
        raise ValueError(f"--hp expects KEY=VALUE (YAML value), got {text!r}")
    key, value = text.split("=", 1)
    return key.strip(), yaml.safe_load(value)
