"""Learned agents (SB3 PPO, A2C, SAC, TD3, DQN): load them safely and predict without wrapping the env.

What ``lorentz-gym train --algo ALGO --action-type TYPE --out DIR`` writes, per agent:

* ``ALGO-TYPE.zip``: the SB3 model, SB3's own format (``model.save``);
* ``ALGO-TYPE.vecnormalize.npz``: the VecNormalize observation statistics as plain arrays
  (``mean``, ``var``, ``clip_obs``, ``epsilon``; no pickle), when the agent was trained with
  normalization;
* ``ALGO-TYPE.manifest.json``: how it was trained (command, seed, versions, hyperparameters,
  evaluations) and the SHA-256 of every other file.

Loading is built so that no file is ever unpickled and nothing runs code:

* the manifest is JSON; every file it lists must exist and match its recorded SHA-256 (a
  damaged or swapped file raises ``ValueError`` naming it);
* the manifest's algorithm, action type and observation shape must match the env (and the
  network's output size the env's action space);
* the statistics are read with ``np.load(allow_pickle=False)``; a missing statistics file is an
  error when the manifest says the agent was trained with normalization;
* from the zip only the member ``policy.pth`` is read, with ``torch.load(weights_only=True)``
  (tensors only, no unpickling of objects); the zip's ``data`` member, which SB3's ``load``
  deserializes with cloudpickle, is never read. The actor network then runs in float64 numpy.

**An SB3 zip from an untrusted source is code**: ``PPO.load`` (and every SB3 ``load``) unpickles
the spaces, schedules and other objects in the zip's ``data`` member, which can run anything. Load
third-party zips with this module's :func:`load_learned_policy_from_files` (which reads only the
weights), or with SB3 only if you trust where they came from.

Prediction follows SB3's ``predict(observation, state=None, episode_start=None,
deterministic=True) -> (action, state)`` for one observation or a batch.
``import agents.learned`` imports numpy only; torch is imported when a policy is loaded.
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import warnings
import zipfile
from collections.abc import Mapping
from pathlib import Path
from pickle import UnpicklingError  # the exception class only: nothing here unpickles
from typing import Any

import numpy as np

__all__ = [
    "ALGOS",
    "ACTION_TYPES",
    "TRAINED_DIR",
    "LearnedPolicy",
    "check_algo_action_type",
    "load_learned_policy",
    "load_learned_policy_from_files",
    "read_obs_stats",
    "sha256_of",
    "trained_paths",
    "write_obs_stats",
]

TRAINED_DIR = Path(__file__).resolve().parent / "trained"
ACTION_TYPES = ("continuous", "discrete")
#: algorithm -> the action types SB3 supports for it on this env
ALGOS: dict[str, tuple[str, ...]] = {
    "ppo": ("continuous", "discrete"),
    "a2c": ("continuous", "discrete"),
    "sac": ("continuous",),
    "td3": ("continuous",),
    "dqn": ("discrete",),
}
#: SB3's default activation of each algorithm's MlpPolicy (used when a manifest does not say)
DEFAULT_ACTIVATION = {"ppo": "tanh", "a2c": "tanh", "sac": "relu", "td3": "relu", "dqn": "relu"}
#: activation classes that compute one of the numpy actor's functions by another kernel (lower-case class name ->
#: the function): ``agents.activations.FastTanh`` is ``tanh``
ACTIVATION_ALIASES = {"fasttanh": "tanh"}
#: the keys of the statistics file (float64 arrays / scalars)
STATS_KEYS = ("mean", "var", "clip_obs", "epsilon")


def check_algo_action_type(algo: str, action_type: str) -> None:
    """Raise ``ValueError`` unless ``algo`` supports ``action_type`` (the message names the supported pairs)."""
    pairs = ", ".join(f"{a}: {'/'.join(t)}" for a, t in ALGOS.items())
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {list(ALGOS)}, got {algo!r} (supported pairs: {pairs})")
    if action_type not in ACTION_TYPES:
        raise ValueError(f"action_type must be one of {list(ACTION_TYPES)}, got {action_type!r}")
    if action_type not in ALGOS[algo]:
        raise ValueError(
            f"algo {algo!r} does not support action_type {action_type!r}; it supports {list(ALGOS[algo])} "
            f"(supported pairs: {pairs})"
        )


def trained_paths(
    algo: str, action_type: str, directory: str | Path = TRAINED_DIR, family: str | None = None
) -> dict[str, Path]:
    """Paths of the model zip, observation statistics and manifest of ``algo``/``action_type`` in ``directory``.

    ``family`` names an env other than LorentzPendulum-v0's (``"eccentric"``: the agents of
    ``LorentzPendulumEccentric-v0``, stem ``ALGO-eccentric-TYPE``).
    """
    check_algo_action_type(algo, action_type)
    d = Path(directory)
    stem = f"{algo}-{action_type}" if family is None else f"{algo}-{family}-{action_type}"
    return {
        "model": d / f"{stem}.zip",
        "vecnormalize": d / f"{stem}.vecnormalize.npz",
        "manifest": d / f"{stem}.manifest.json",
    }


def sha256_of(path: str | Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# -- observation statistics (plain arrays, no pickle) ---------------------------------------------
def write_obs_stats(path: str | Path, mean: Any, var: Any, clip_obs: float, epsilon: float) -> None:
    """Write VecNormalize observation statistics as an ``.npz`` of float64 arrays (no objects, no pickle)."""
    with open(path, "wb") as f:
        np.savez(
            f,
            mean=np.asarray(mean, dtype=np.float64),
            var=np.asarray(var, dtype=np.float64),
            clip_obs=np.float64(clip_obs),
            epsilon=np.float64(epsilon),
        )


def read_obs_stats(
    path: str | Path, obs_shape: tuple[int, ...] | None = None
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Read ``(mean, var, clip_obs, epsilon)`` from a statistics ``.npz`` without unpickling.

    Raises ``ValueError`` naming the file if it is not such an ``.npz`` (a pickle, a damaged file,
    missing keys, non-finite values, a negative variance or, with ``obs_shape``, the wrong shape).
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            if not isinstance(data, Mapping) and not hasattr(data, "files"):
                raise ValueError("not an .npz archive")
            missing = [k for k in STATS_KEYS if k not in data.files]
            if missing:
                raise ValueError(f"missing arrays {missing} (expected {list(STATS_KEYS)})")
            arrays = {k: np.asarray(data[k]) for k in STATS_KEYS}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"observation statistics {path}: unreadable as a plain .npz ({exc})") from exc
    for k, a in arrays.items():
        if a.dtype.kind != "f" or not np.all(np.isfinite(a)):
            raise ValueError(f"observation statistics {path}: {k!r} must be finite floats, got {a.dtype}")
    mean, var = arrays["mean"].astype(np.float64), arrays["var"].astype(np.float64)
    if mean.shape != var.shape or mean.ndim != 1:
        raise ValueError(
            f"observation statistics {path}: mean/var must be 1-D of one shape, got {mean.shape}, {var.shape}"
        )
    if obs_shape is not None and mean.shape != tuple(obs_shape):
        raise ValueError(
            f"observation statistics {path}: shape {mean.shape} does not match the observation {tuple(obs_shape)}"
        )
    if np.any(var < 0):
        raise ValueError(f"observation statistics {path}: negative variance")
    clip_obs, eps = float(arrays["clip_obs"]), float(arrays["epsilon"])
    if clip_obs <= 0 or eps <= 0:
        raise ValueError(f"observation statistics {path}: clip_obs and epsilon must be > 0, got {clip_obs}, {eps}")
    return mean, var, clip_obs, eps


# -- the model's weights (policy.pth only, weights_only) -------------------------------------------
def read_policy_state_dict(model_path: str | Path) -> dict[str, np.ndarray]:
    """The SB3 policy's ``state_dict`` from ``model_path``'s ``policy.pth``, as float64 numpy arrays.

    Reads only that member of the zip, with ``torch.load(weights_only=True)`` (tensors and plain
    containers only, no arbitrary unpickling); the zip's pickled ``data`` member is not touched.
    """
    import torch

    model_path = Path(model_path)
    try:
        with zipfile.ZipFile(model_path) as archive:
            if "policy.pth" not in archive.namelist():
                raise ValueError("no policy.pth member (not an SB3 model zip)")
            raw = archive.read("policy.pth")
        state = torch.load(io.BytesIO(raw), map_location="cpu", weights_only=True)
    except (zipfile.BadZipFile, OSError, EOFError, RuntimeError, ValueError, UnpicklingError) as exc:
        # UnpicklingError: torch's weights-only reader refused an object (it never builds one)
        raise ValueError(f"model {model_path}: cannot read its weights ({str(exc).splitlines()[0]})") from exc
    if not isinstance(state, Mapping):
        raise ValueError(f"model {model_path}: policy.pth is not a state dict")
    return {str(k): v.detach().cpu().numpy().astype(np.float64) for k, v in state.items() if hasattr(v, "detach")}


def _sequential(state: Mapping[str, np.ndarray], prefix: str, activation: str, last_activation: bool) -> list[tuple]:
    """Layers of an ``nn.Sequential`` of Linear layers at ``prefix`` with ``activation`` between them."""
    pattern = re.compile(re.escape(prefix) + r"\.(\d+)\.weight$")
    idx = sorted(int(m.group(1)) for k in state if (m := pattern.match(k)))
    layers: list[tuple] = []
    for j, i in enumerate(idx):
        layers.append(("linear", state[f"{prefix}.{i}.weight"], state[f"{prefix}.{i}.bias"]))
        if j < len(idx) - 1 or last_activation:
            layers.append((activation, None, None))
    return layers


def _linear(state: Mapping[str, np.ndarray], name: str) -> tuple:
    return ("linear", state[f"{name}.weight"], state[f"{name}.bias"])


def actor_layers(algo: str, state: Mapping[str, np.ndarray], activation: str) -> list[tuple]:
    """The deterministic actor (or Q-network, DQN) of an SB3 ``MlpPolicy`` as numpy layers.

    PPO/A2C: ``mlp_extractor.policy_net`` then ``action_net`` (the Gaussian mean or the logits);
    SAC: ``actor.latent_pi`` then ``actor.mu`` then tanh; TD3: ``actor.mu`` (ends in tanh); DQN:
    ``q_net.q_net`` (the Q-values).
    """
    if activation not in ("tanh", "relu"):
        raise ValueError(f"activation must be 'tanh' or 'relu', got {activation!r}")
    try:
        if algo in ("ppo", "a2c"):
            layers = _sequential(state, "mlp_extractor.policy_net", activation, True)
            layers.append(_linear(state, "action_net"))
        elif algo == "sac":
            layers = _sequential(state, "actor.latent_pi", activation, True)
            layers += [_linear(state, "actor.mu"), ("tanh", None, None)]
        elif algo == "td3":
            layers = _sequential(state, "actor.mu", activation, False) + [("tanh", None, None)]
        elif algo == "dqn":
            layers = _sequential(state, "q_net.q_net", activation, False)
        else:
            raise ValueError(f"algo must be one of {list(ALGOS)}, got {algo!r}")
    except KeyError as exc:
        raise ValueError(f"the weights are not those of an SB3 {algo.upper()} MlpPolicy (missing {exc})") from exc
    if not layers or layers[0][0] != "linear":
        raise ValueError(f"the weights are not those of an SB3 {algo.upper()} MlpPolicy")
    return layers


def check_network_inputs(layers: list[tuple], obs_dim: int, observation_features: str | None) -> int:
    """``ValueError`` unless the network's first layer takes the ``obs_dim`` observation entries plus the
    input features ``observation_features`` (:mod:`agents.features`); returns the feature count."""
    from agents.features import FEATURE_SETS, feature_dim

    n_in, n_features = layers[0][1].shape[1], feature_dim(observation_features)
    if n_in != obs_dim + n_features:
        named = f" plus {n_features} {observation_features!r} features" if n_features else ""
        raise ValueError(
            f"the network takes {n_in} inputs, the observation has {obs_dim}{named}: an agent trained with "
            f"other policy input features? pass observation_features= one of {sorted(FEATURE_SETS)} or None "
            "(its manifest's 'observation_features' entry)"
        )
    return n_features


class LearnedPolicy:
    """A trained SB3 agent's actor in numpy, with the observation normalization it was trained with.

    Attributes:
        algo: "ppo", "a2c", "sac", "td3" or "dqn".
        action_type: "continuous" or "discrete".
        obs_mean, obs_var: VecNormalize running mean / variance of the observation (None: no normalization).
        clip_obs, epsilon: VecNormalize's clipping bound and epsilon.
        manifest: the training manifest (dict; empty when loaded from files without one).
        observation_space, action_space: the env's spaces.
    """

    def __init__(
        self,
        algo: str,
        layers: list[tuple],
        observation_space: Any,
        action_space: Any,
        obs_mean: np.ndarray | None = None,
        obs_var: np.ndarray | None = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        manifest: dict[str, Any] | None = None,
        log_std: np.ndarray | None = None,
        observation_features: str | None = None,
        action_scale: float | None = None,
    ) -> None:
        from gymnasium import spaces

        from agents.actions import check_action_scale

        self.algo = algo
        self._layers = layers
        self.observation_space = observation_space
        self.action_space = action_space
        self.action_type = "discrete" if isinstance(action_space, spaces.Discrete) else "continuous"
        self.obs_mean = None if obs_mean is None else np.asarray(obs_mean, dtype=np.float64)
        self.obs_var = None if obs_var is None else np.asarray(obs_var, dtype=np.float64)
        self.clip_obs = float(clip_obs)
        self.epsilon = float(epsilon)
        self.manifest = dict(manifest or {})
        self._log_std = None if log_std is None else np.asarray(log_std, dtype=np.float64)
        self._rng = np.random.default_rng()
        self.observation_features = observation_features
        check_network_inputs(layers, observation_space.shape[0], observation_features)
        if action_scale is not None and self.action_type == "discrete":
            raise ValueError("action_scale applies to continuous actions only; got a discrete policy")
        self.action_scale = None if action_scale is None else check_action_scale(action_scale)
        n_out = next(w for kind, w, _ in reversed(layers) if kind == "linear").shape[0]
        want_out = int(action_space.n) if self.action_type == "discrete" else int(np.prod(action_space.shape))
        if n_out != want_out:
            raise ValueError(
                f"the network has {n_out} outputs, the env's {self.action_type} action space needs {want_out} "
                f"({action_space}): a model of another action type or level count?"
            )

    def seed(self, seed: int | None) -> None:
        """Seed the sampler of ``deterministic=False`` predictions."""
        self._rng = np.random.default_rng(seed)

    def inputs(self, observation: Any) -> np.ndarray:
        """The network's inputs for env observation(s): the policy input features appended
        (:func:`agents.features.with_features`, when the agent was trained with them), then :meth:`normalize`."""
        from agents.features import with_features

        if self.observation_features is None:
            return self.normalize(observation)
        return self.normalize(with_features(observation, self.observation_features))

    def normalize(self, observation: Any) -> np.ndarray:
        """Apply the training-time VecNormalize observation transform (float32, as SB3 feeds it) to network
        inputs (the observation with its features, if any)."""
        obs = np.asarray(observation, dtype=np.float64)
        if self.obs_mean is not None:
            obs = np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon), -self.clip_obs, self.clip_obs)
        return obs.astype(np.float32)

    def _forward(self, x: np.ndarray) -> np.ndarray:
        # float64 numpy, row by row in effect: each output is an elementwise product summed over
        # the input axis, so a row's result does not depend on the batch it is in.
        for kind, weight, bias in self._layers:
            if kind == "linear":
                x = (x[:, None, :] * weight[None, :, :]).sum(axis=-1) + bias
            elif kind == "tanh":
                x = np.tanh(x)
            else:
                x = np.maximum(x, 0.0)
        return x

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        """SB3-style prediction: (action, None) for one observation (8,) or a batch (N, 8).

        Deterministic: PPO/A2C the Gaussian mean clipped to the action bounds, or the most likely
        level (discrete); SAC/TD3 the squashed actor output scaled to the bounds; DQN the level of
        highest Q. ``deterministic=False`` samples (PPO/A2C: the Gaussian with the learned log σ,
        then clipped, or the categorical over the logits); SAC, TD3 and DQN are deterministic only
        (``ValueError``). A continuous agent trained with a policy output scale ``k`` (``action_scale``,
        :mod:`agents.actions`) returns the env action ``clip(k a, -1, 1)`` of that action ``a``.
        """
        obs = np.asarray(observation)
        shape = self.observation_space.shape
        if obs.shape[-1:] != shape or obs.ndim not in (1, 2):
            raise ValueError(f"observation must have shape {shape} or (N, {shape[0]}), got {obs.shape}")
        x = self.inputs(obs).astype(np.float64)
        x = x.reshape(-1, x.shape[-1])
        out = self._forward(x)
        if not deterministic and self.algo not in ("ppo", "a2c"):
            raise ValueError(f"{self.algo} policies predict deterministically only (deterministic=True)")
        if self.action_type == "discrete":
            if deterministic:
                action = np.argmax(out, axis=1)
            else:
                p = np.exp(out - out.max(axis=1, keepdims=True))
                p /= p.sum(axis=1, keepdims=True)
                action = np.array([self._rng.choice(p.shape[1], p=row) for row in p])
            return (action[0] if obs.ndim == 1 else action), None
        low = self.action_space.low.astype(np.float64)
        high = self.action_space.high.astype(np.float64)
        if self.algo in ("sac", "td3"):  # squashed to [-1, 1]; SB3 rescales to the bounds
            out = low + 0.5 * (out + 1.0) * (high - low)
        elif not deterministic:
            std = np.exp(self._log_std) if self._log_std is not None else np.ones(out.shape[1])
            out = out + std * self._rng.standard_normal(out.shape)
        action = np.clip(out, low, high).astype(self.action_space.dtype)
        if self.action_scale is not None:
            from agents.actions import scaled_action

            action = scaled_action(action, self.action_scale)
        return (action[0] if obs.ndim == 1 else action), None

    def __call__(self, observation: Any) -> np.ndarray:
        """Deterministic action(s) for ``observation`` (one or a batch)."""
        return self.predict(observation, deterministic=True)[0]


# -- loading -----------------------------------------------------------------------------------------
def _spaces_for(action_type: str, n_levels: int, obs_dim: int) -> tuple[Any, Any]:
    from gymnasium import spaces

    obs_space = spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
    if action_type == "discrete":
        return obs_space, spaces.Discrete(n_levels)
    return obs_space, spaces.Box(-1.0, 1.0, (1,), np.float32)


def check_manifest_files(manifest: Mapping[str, Any], directory: Path, source: Path) -> None:
    """Every file the manifest lists exists in ``directory`` and has its recorded SHA-256 (else ``ValueError``)."""
    files = manifest.get("files")
    if not isinstance(files, Mapping) or "model" not in files:
        raise ValueError(f"manifest {source}: no 'files' entry with the model's SHA-256")
    for role, entry in files.items():
        if not isinstance(entry, Mapping) or not isinstance(entry.get("path"), str) or "sha256" not in entry:
            raise ValueError(f"manifest {source}: files[{role!r}] must have 'path' and 'sha256'")
        name = Path(entry["path"])
        if name.name != entry["path"]:
            raise ValueError(f"manifest {source}: files[{role!r}] path must be a bare file name, got {entry['path']!r}")
        path = directory / name
        if not path.is_file():
            raise ValueError(f"{path} is missing (listed in the manifest {source} as {role!r})")
        digest = sha256_of(path)
        if digest != entry["sha256"]:
            raise ValueError(
                f"{path} does not match its manifest {source}: sha256 {digest[:16]}... recorded "
                f"{str(entry['sha256'])[:16]}... (a damaged, replaced or swapped file)"
            )


def _activation_of(manifest: Mapping[str, Any], algo: str) -> str:
    act = manifest.get("activation")
    if act is None:
        text = str((manifest.get("hyperparams") or {}).get("policy_kwargs", ""))
        m = re.search(r"activation_fn\s*=\s*(?:nn\.)?(\w+)", text)
        act = m.group(1).lower() if m else DEFAULT_ACTIVATION[algo]
        act = ACTIVATION_ALIASES.get(act, act)
    return str(act)


def load_learned_policy_from_files(
    model_path: str | Path,
    vecnormalize_path: str | Path | None = None,
    manifest_path: str | Path | None = None,
    *,
    algo: str | None = None,
    action_type: str | None = None,
    n_levels: int = 7,
    activation: str | None = None,
    obs_dim: int = 8,
    observation_features: str | None = None,
    action_scale: float | None = None,
) -> LearnedPolicy:
    """Load an SB3 model zip (weights only) and, if given, its statistics and manifest.

    With a manifest, the files it lists are checked against their SHA-256 first and ``algo`` /
    ``action_type`` / ``activation`` come from it (given ones must agree); without one they must
    be given (``activation`` defaults to SB3's for the algorithm). ``vecnormalize_path`` is an
    ``.npz`` written by :func:`write_obs_stats`; when the manifest records normalization it is
    required. ``observation_features``: the policy input feature set (:mod:`agents.features`) the
    agent was trained on; a manifest's ``observation_features`` entry decides it (absent: none); likewise
    ``action_scale``, the policy output scale (:mod:`agents.actions`) and the manifest's ``action_scale``.
    """
    model_path = Path(model_path)
    if not model_path.is_file():
        raise FileNotFoundError(f"no model at {model_path}")
    manifest: dict[str, Any] = {}
    if manifest_path is not None:
        manifest_path = Path(manifest_path)
        try:
            manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"manifest {manifest_path}: unreadable ({exc})") from exc
        if not isinstance(manifest, dict):
            raise ValueError(f"manifest {manifest_path}: expected a JSON object")
        check_manifest_files(manifest, manifest_path.parent, manifest_path)
        for key, given in (("algo", algo), ("action_type", action_type)):
            if given is not None and manifest.get(key) != given:
                raise ValueError(f"manifest {manifest_path}: {key} is {manifest.get(key)!r}, expected {given!r}")
        algo, action_type = manifest.get("algo"), manifest.get("action_type")
        obs_dim = int((manifest.get("observation_shape") or [obs_dim])[0])
        recorded = manifest.get("observation_features")
        if observation_features is not None and recorded != observation_features:
            raise ValueError(
                f"manifest {manifest_path}: observation_features is {recorded!r}, expected {observation_features!r}"
            )
        observation_features = recorded
        recorded_scale = manifest.get("action_scale")
        if action_scale is not None and recorded_scale != action_scale:
            raise ValueError(f"manifest {manifest_path}: action_scale is {recorded_scale!r}, expected {action_scale!r}")
        action_scale = recorded_scale
        n_levels = int(manifest.get("n_actions", n_levels)) if action_type == "discrete" else n_levels
        if manifest.get("normalize") is not None and vecnormalize_path is None:
            raise ValueError(
                f"manifest {manifest_path} says the agent was trained with normalization: statistics needed"
            )
    if algo is None:
        raise ValueError("algo is needed when no manifest is given")
    if (
        manifest.get("normalize") is not None
        and vecnormalize_path is not None
        and not Path(vecnormalize_path).is_file()
    ):
        raise ValueError(
            f"{vecnormalize_path} is missing, but the manifest says the agent was trained with observation "
            "normalization (without it the agent acts on wrong inputs)"
        )
    state = read_policy_state_dict(model_path)
    act = activation or (_activation_of(manifest, str(algo)) if manifest else DEFAULT_ACTIVATION[str(algo)])
    layers = actor_layers(str(algo), state, act)
    if action_type is None:  # no manifest: the network's output size tells
        n_out = next(w for kind, w, _ in reversed(layers) if kind == "linear").shape[0]
        action_type = "continuous" if algo in ("sac", "td3") or (algo in ("ppo", "a2c") and n_out == 1) else "discrete"
        n_levels = n_out if action_type == "discrete" else n_levels
    check_algo_action_type(str(algo), str(action_type))
    n_features = check_network_inputs(layers, obs_dim, observation_features)  # before the statistics' shape
    obs_space, act_space = _spaces_for(str(action_type), n_levels, obs_dim)
    mean = var = None
    clip_obs, eps = 10.0, 1e-8
    if vecnormalize_path is not None:
        mean, var, clip_obs, eps = read_obs_stats(vecnormalize_path, (obs_dim + n_features,))
    log_std = state.get("log_std") if algo in ("ppo", "a2c") else None
    return LearnedPolicy(
        str(algo),
        layers,
        obs_space,
        act_space,
        mean,
        var,
        clip_obs,
        eps,
        manifest,
        log_std,
        observation_features,
        action_scale,
    )


def env_config(env: Any) -> Any:
    """The EnvConfig of a gym env (wrapped or not), the native vector env, an SB3 VecEnv, or an EnvConfig."""
    from lorentz_gym.config import EnvConfig

    if isinstance(env, EnvConfig):
        return env
    for candidate in (env, getattr(env, "unwrapped", None)):
        cfg = getattr(candidate, "config", None)
        if cfg is not None and hasattr(cfg, "action_type"):
            return cfg
    get_attr = getattr(env, "get_attr", None)
    if callable(get_attr):  # SB3 VecEnv
        try:
            cfg = get_attr("config", [0])[0]
        except (AttributeError, IndexError):
            cfg = None
        if cfg is not None and hasattr(cfg, "action_type"):
            return cfg
    raise ValueError(f"env must be a LorentzPendulum env (single, vector or SB3 VecEnv), got {type(env).__name__}")


def _observation_shape(cfg: Any) -> tuple[int, ...]:
    return tuple(int(n) for n in cfg.observation_space().shape)


def ecc_observation_shape() -> tuple[int, ...]:
    """The observation shape of ``LorentzPendulumEccentric-v0`` (10,)."""
    from lorentz_gym.eccentric import ECC_OBS_DIM

    return (ECC_OBS_DIM,)


def _eccentric_config(env: Any) -> Any:
    """The EccentricConfig of a ``LorentzPendulumEccentric-v0`` env (single, vector, SB3 VecEnv), else None."""
    from lorentz_gym.eccentric import EccentricConfig

    if isinstance(env, EccentricConfig):
        return env
    for candidate in (env, getattr(env, "unwrapped", None), getattr(env, "venv", None)):
        cfg = getattr(candidate, "eccentric_config", None)
        if isinstance(cfg, EccentricConfig):
            return cfg
    get_attr = getattr(env, "get_attr", None)
    if callable(get_attr):  # SB3 VecEnv
        try:
            cfg = get_attr("eccentric_config", [0])[0]
        except (AttributeError, IndexError):
            return None
        return cfg if isinstance(cfg, EccentricConfig) else None
    return None


def load_learned_policy(algo: str, env: Any, directory: str | Path = TRAINED_DIR) -> LearnedPolicy:
    """Load the ``algo`` agent for ``env``'s action type from ``directory`` (default: the shipped agents).

    Works for a single env (wrapped or not), the native vector env, SB3 VecEnvs and a bare
    :class:`~lorentz_gym.config.EnvConfig`; on ``LorentzPendulumEccentric-v0`` (or a bare
    :class:`~lorentz_gym.eccentric.EccentricConfig`) it loads that env's agents,
    ``ALGO-eccentric-TYPE.*``; the env need not be wrapped in VecNormalize. Checks
    every file against the manifest (see the module docstring), the manifest's action type,
    observation shape and level count against the env, and warns if the env's ``alpha_max``,
    ``alpha_levels``, ``dt``, ``max_rate`` or ``params`` differ from the training ones. Raises
    ``ValueError`` for an algorithm/action type pair SB3 does not support (naming the supported ones).
    """
    ecc = _eccentric_config(env)  # LorentzPendulumEccentric-v0: its own agents (ALGO-eccentric-TYPE)
    cfg = ecc.env if ecc is not None else env_config(env)
    check_algo_action_type(algo, cfg.action_type)
    paths = trained_paths(algo, cfg.action_type, directory, family=None if ecc is None else "eccentric")
    if not paths["manifest"].is_file():
        hint = f"`lorentz-gym train --algo {algo} --action-type {cfg.action_type} --out {Path(directory)}`"
        if ecc is not None:
            hint = f"`python benchmarks/eccentric_train.py --action-type {cfg.action_type} --out {Path(directory)}`"
        if not paths["model"].is_file():
            raise FileNotFoundError(f"no {algo} agent at {paths['model']}; train one with {hint}")
        raise ValueError(f"{paths['manifest']} is missing: the model {paths['model']} cannot be checked")
    manifest = json.loads(paths["manifest"].read_text(encoding="utf-8"))
    if manifest.get("action_type") != cfg.action_type:
        raise ValueError(
            f"manifest {paths['manifest']}: action_type {manifest.get('action_type')!r}, env has {cfg.action_type!r}"
        )
    obs_shape = _observation_shape(cfg) if ecc is None else ecc_observation_shape()
    if tuple(manifest.get("observation_shape") or obs_shape) != obs_shape:
        recorded = manifest.get("observation_shape")
        raise ValueError(f"manifest {paths['manifest']}: observation_shape {recorded}, env has {list(obs_shape)}")
    n_levels = len(cfg.alpha_levels)
    if cfg.action_type == "discrete" and int(manifest.get("n_actions", n_levels)) != n_levels:
        raise ValueError(
            f"the {algo} agent has {manifest.get('n_actions')} actions, the env has {n_levels} alpha_levels"
        )
    trained_norm = manifest.get("normalize") is not None
    stats = paths["vecnormalize"] if trained_norm else None
    if trained_norm and not paths["vecnormalize"].is_file():
        raise ValueError(
            f"{paths['vecnormalize']} is missing, but the manifest {paths['manifest']} says the agent was trained "
            "with observation normalization (without it the agent acts on wrong inputs)"
        )
    policy = load_learned_policy_from_files(
        paths["model"], stats, paths["manifest"], algo=algo, action_type=cfg.action_type, n_levels=n_levels
    )
    trained = manifest.get("env_kwargs", {})
    current = cfg.to_kwargs()
    defaults = _default_kwargs()
    for key in ("alpha_max", "alpha_levels", "dt", "max_rate", "params"):
        value = trained.get(key, defaults.get(key))
        now = current.get(key)
        if key == "params" and isinstance(value, dict) and isinstance(now, dict):
            # compare the fields the manifest records (fields added to SatelliteParams later keep their defaults)
            now = {k: now.get(k) for k in value}
        if value is not None and now != value:
            warnings.warn(
                f"env {key}={current.get(key)!r} differs from the {algo} agent's training value {value!r}", stacklevel=2
            )
    return policy


def _default_kwargs() -> dict[str, Any]:
    from lorentz_gym.config import EnvConfig

    return EnvConfig().to_kwargs()
