"""Demonstrations from the DP for on-policy training: a cloned warm start and a cloning loss that fades out.

Why (agents/README.md, "Round 22"): pure-RL PPO holds the target as often as the DP but captures 1.7-2x later.
Along its approaches it falls behind the DP's time to go in the commands it gives at partial charge
(``benchmarks/capture_split.py``, *DP periods lost*), and no change of the discount, reward, exploration,
rollout, network or trust region moved that in rounds 16-22: PPO settles on a soft, slow swing-up. Started
from a clone of the DP, PPO drifts back to one (round 22's probe IM0); with a cloning loss beside its own that
fades out over the run (in the spirit of DAPG, Rajeswaran et al. 2018), it keeps the DP's approach and learns
the hold.

What the trainer does when a YAML entry has an ``imitation`` key (:class:`ImitationSettings`; not a Zoo key):

1. **Demonstrations.** The teacher (:class:`agents.policies.optimal.BankOptimalPolicy`: the DP's lookahead for
   any target from a bank of solved targets, then its hold) acts in the training VecEnv itself, with its start
   curriculum, for ``steps`` steps per env; the states (raw observations, with any policy input features), the
   teacher's actions and the env's (normalized) rewards are kept. These env steps come on top of the PPO
   budget; the manifest counts them (``imitation.env_steps``). VecNormalize's running statistics (observations
   and returns) start from them, as they would from any first rollout.
2. **Warm start.** The policy mean is fitted to the teacher's actions (on its approach states only, unless
   ``clone_hold``: the hold keeps an integrator that a memoryless policy cannot copy, and PPO learns a hold of
   its own) for ``epochs`` passes (minibatches of
   ``batch_size``, Adam at ``learning_rate``): squared error where the teacher's charge is partial, and where it
   is full (``|a| >= 0.99``) a hinge ``relu(1 + margin - sign(a) mu)^2`` that puts the mean past the bound by
   ``margin``, since a mean at the bound leaves half the samples short of full charge; on discrete actions the
   cross-entropy of the teacher's level. The value function is
   fitted to the discounted returns of the first half of each env's demonstration (the rest is truncated).
   Then log sigma is set to ``log_std``.
3. **Cloning beside PPO.** After every PPO update, ``aux_steps`` minibatch steps of the same cloning loss on the
   teacher's approach states (those where its hold does not act, at least ``aux_min_distance`` from the
   target), normalized with the current statistics, by an Adam of its own whose learning rate falls linearly from
   ``learning_rate`` to 0 over the first ``aux_fraction`` of the run, so the last updates are PPO's alone.

The teacher is the DP, so an agent trained this way is PPO with DP demonstrations, not pure RL; the project
says so wherever it reports one (its manifest's ``imitation`` entry, the learning report). Both PPO entries of
``agents/hyperparams/ppo.yml`` use it, with ``aux_fraction: 0.8`` and actuator-gain randomization: the continuous
one since round 23 (probe IM8; since round 25 probe IM11, IM8 with minibatch 4 096 x 3 epochs), the discrete one
since round 24 (probe DIG; since round 26 probe DIG99, DIG at gamma 0.99; agents/README.md, "Round 23" to
"Round 26"); ``--hp imitation=null`` trains an entry without it, ``--hp 'imitation={}'`` with the defaults here,
round 22's probe IM5 ("Round 22": what it buys in capture time and what it costs). PPO and A2C, on either action
type.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

__all__ = [
    "IMITATION_ALGOS",
    "CloningCallback",
    "Demonstrations",
    "ImitationSettings",
    "check_imitation",
    "cloning_learning_rate",
    "cloning_loss",
    "collect_demonstrations",
    "discounted_returns",
    "warm_start",
]

#: the algorithms whose policies the cloning knows (SB3 ActorCriticPolicy with a Gaussian head)
IMITATION_ALGOS = ("ppo", "a2c")
#: a teacher action at or beyond this fraction of the bound is "full charge" (the hinge, not the squared error)
FULL_CHARGE = 0.99


@dataclass(frozen=True)
class ImitationSettings:
    """The ``imitation`` entry of a YAML recipe (see the module docstring). Units: env steps, passes, samples.

    Attributes:
        steps: demonstration steps per training env (an integer in [2, 10 000]).
        epochs: warm-start passes over the demonstrations (an integer in [0, 1 000]; 0: none).
        batch_size: samples per cloning minibatch (an integer in [1, 1 000 000]).
        learning_rate: Adam's learning rate of the warm start and the start of the cloning beside PPO (in (0, 1]).
        margin: how far past the bound the hinge puts the mean where the teacher is at full charge (in [0, 10]).
        log_std: log sigma of the policy after the warm start (in [-20, 2]; None: the policy's own; continuous
            actions only, a categorical policy has none).
        aux_steps: cloning minibatch steps after every PPO update (an integer in [0, 1 000]; 0: none).
        aux_min_distance: the cloning beside PPO uses the approach states at least this far from the target (the
            env's distance: rad and omega0; in [0, pi]; 0: every approach state).
        aux_fraction: the share of the run over which the cloning's learning rate falls to 0 (in (0, 1]; 1: the
            whole run; 0.8: the last fifth of the run is PPO's alone).
        clone_hold: whether the warm start clones the teacher's hold too (False: its approach states only).
        n_targets: the teacher's bank of solved targets (an integer in [4, 720]; see
            :class:`agents.policies.optimal.TimeToGoTable`).
    """

    steps: int = 400
    epochs: int = 20
    batch_size: int = 2048
    learning_rate: float = 1e-3
    margin: float = 0.3
    log_std: float | None = -1.0
    aux_steps: int = 4
    aux_min_distance: float = 0.0
    aux_fraction: float = 1.0
    clone_hold: bool = False
    n_targets: int = 128

    def __post_init__(self) -> None:
        from lorentz_gym.validate import finite_real

        for name, low, high in (
            ("steps", 2, 10_000),
            ("epochs", 0, 1_000),
            ("batch_size", 1, 1_000_000),
            ("aux_steps", 0, 1_000),
            ("n_targets", 4, 720),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
                raise ValueError(f"imitation.{name} must be an integer in [{low}, {high}], got {value!r}")
            object.__setattr__(self, name, int(value))
        lr = finite_real("imitation.learning_rate", self.learning_rate, low=0.0, high=1.0, low_open=True)
        object.__setattr__(self, "learning_rate", lr)
        object.__setattr__(self, "margin", finite_real("imitation.margin", self.margin, low=0.0, high=10.0))
        near = finite_real("imitation.aux_min_distance", self.aux_min_distance, low=0.0, high=math.pi)
        object.__setattr__(self, "aux_min_distance", near)
        share = finite_real("imitation.aux_fraction", self.aux_fraction, low=0.0, high=1.0, low_open=True)
        object.__setattr__(self, "aux_fraction", share)
        if not isinstance(self.clone_hold, bool):
            raise ValueError(f"imitation.clone_hold must be true or false, got {self.clone_hold!r}")
        if self.log_std is not None:
            object.__setattr__(self, "log_std", finite_real("imitation.log_std", self.log_std, low=-20.0, high=2.0))

    @classmethod
    def from_mapping(cls, value: Any) -> ImitationSettings:
        """Settings from a YAML mapping (unknown keys raise ``ValueError`` listing the known ones)."""
        if not isinstance(value, Mapping):
            raise ValueError(f"imitation must be a mapping of settings or null, got {value!r}")
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(value) - set(known))
        if unknown:
            raise ValueError(f"imitation: unknown setting(s) {unknown}; known: {known}")
        return cls(**dict(value))

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def check_imitation(algo: str, action_type: str) -> None:
    """``ValueError`` unless demonstrations can train ``algo`` on ``action_type`` actions (PPO and A2C, either
    action type)."""
    if algo not in IMITATION_ALGOS or action_type not in ("continuous", "discrete"):
        raise ValueError(
            f"imitation trains {'/'.join(IMITATION_ALGOS)} only, got {algo} ({action_type}); "
            "leave the key out (or --hp imitation=null)"
        )


@dataclass
class Demonstrations:
    """The teacher's rollout in the training VecEnv: per step ``t`` and env ``i``, the raw network input
    ``obs[t, i]`` (the env's observation with any policy input features, before normalization), the teacher's
    action ``actions[t, i]`` (continuous: alpha / alpha_max; discrete: the level index, as a float), the training
    reward ``rewards[t, i]`` (normalized when the
    VecEnv normalizes it), ``dones[t, i]`` and ``holding[t, i]`` (the teacher's hold acted)."""

    obs: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    dones: np.ndarray
    holding: np.ndarray


def _raw_obs(venv: Any, obs: np.ndarray) -> np.ndarray:
    """The network input before VecNormalize's transform (the VecEnv's own observation when it has none)."""
    get = getattr(venv, "get_original_obs", None)
    return np.asarray(get() if callable(get) else obs, dtype=np.float64)


def collect_demonstrations(venv: Any, teacher: Any, steps: int) -> Demonstrations:
    """Roll ``teacher`` (an :class:`agents.policies.optimal.OptimalPolicy`, e.g. the bank one) out in ``venv``
    (the training VecEnv, VecNormalize outermost or none; either action type) for ``steps`` steps per env.

    The teacher reads the state from the observation (:func:`lorentz_gym.task.decode_observation`; the rate is
    exact below the env's ``max_rate``) and keeps its memory (the hold's integrator and engaged flag) per env,
    reset where an episode ends.
    """
    from lorentz_gym.task import OBS_DIM, decode_observation

    cfg = teacher.config
    n = venv.num_envs
    raw = _raw_obs(venv, venv.reset())
    memory = teacher.initial_memory(n)
    obs, actions, rewards, dones, holding = [], [], [], [], []
    for _ in range(steps):
        theta, theta_dot, target = decode_observation(raw[:, :OBS_DIM], cfg.omega0)
        alpha, memory[:, 0], memory[:, 1] = teacher.step(theta, theta_dot, target, memory[:, 0], memory[:, 1])
        action = teacher.encode_action(alpha)  # continuous (n, 1) float32, discrete (n,) level indices
        obs.append(raw)
        actions.append(np.asarray(action, dtype=np.float32).reshape(n, 1))
        holding.append(memory[:, 1] > 0.5)
        next_obs, reward, done, _ = venv.step(action)
        rewards.append(np.asarray(reward, dtype=np.float64))
        dones.append(np.asarray(done, dtype=bool))
        raw = _raw_obs(venv, next_obs)
        if dones[-1].any():
            memory[dones[-1]] = teacher.initial_memory(int(dones[-1].sum()))
    return Demonstrations(*(np.stack(x) for x in (obs, actions, rewards, dones, holding)))


def discounted_returns(rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
    """``G[t] = r[t] + gamma G[t + 1]`` within each env's episodes (``dones[t]``: the episode ended at step t);
    arrays of shape (T, N); the last step's return is its reward (the rollout is cut there)."""
    out = np.zeros_like(rewards, dtype=np.float64)
    g = np.zeros(rewards.shape[1])
    for t in range(rewards.shape[0] - 1, -1, -1):
        g = rewards[t] + gamma * g * ~dones[t]
        out[t] = g
    return out


def cloning_loss(policy: Any, obs: Any, actions: Any, margin: float) -> tuple[Any, Any]:
    """(cloning loss, the value branch's latent) of an SB3 ActorCriticPolicy on normalized network inputs ``obs``
    and teacher actions ``actions`` (torch tensors, (B, D) and (B, 1)). Continuous (a Gaussian head): the squared
    error of the policy mean where the teacher's charge is partial, the hinge ``relu(1 + margin - sign(a) mu)^2``
    where it is full. Discrete (a categorical head): the cross-entropy of the teacher's level index."""
    import torch

    latent_pi, latent_vf = policy.mlp_extractor(policy.extract_features(obs))
    if _categorical(policy):  # the actions are level indices
        logits = policy.action_net(latent_pi)
        return torch.nn.functional.cross_entropy(logits, actions.reshape(-1).long()), latent_vf
    mean = policy.action_net(latent_pi)
    full = actions.abs() >= FULL_CHARGE
    hinge = torch.relu(1.0 + margin - torch.sign(actions) * mean) ** 2
    return torch.where(full, hinge, (mean - actions) ** 2).mean(), latent_vf


def _categorical(policy: Any) -> bool:
    """Whether an SB3 policy has a categorical head (discrete actions), else a Gaussian one."""
    from stable_baselines3.common.distributions import CategoricalDistribution

    return isinstance(policy.action_dist, CategoricalDistribution)


def _normalized(venv: Any, obs: np.ndarray) -> np.ndarray:
    norm = getattr(venv, "normalize_obs", None)
    return np.asarray(norm(obs) if callable(norm) else obs, dtype=np.float32)


def _charge(teacher: Any, actions: np.ndarray) -> np.ndarray:
    """|alpha| / alpha_max of the teacher's recorded actions (continuous: the actions; discrete: their levels)."""
    if teacher.levels is None:
        return np.abs(actions)
    return np.abs(teacher.levels[actions.astype(np.int64)]) / teacher.config.alpha_max


def warm_start(model: Any, venv: Any, settings: ImitationSettings, seed: int) -> tuple[dict[str, Any], Any]:
    """Collect the DP's demonstrations in ``venv`` and fit ``model``'s policy and value to them (module
    docstring, steps 1-2). Returns (the manifest's ``imitation`` record, the :class:`CloningCallback` of step 3,
    or None when ``aux_steps`` is 0). ``seed`` seeds the minibatch order."""
    import torch

    from agents.learned import env_config
    from agents.policies.optimal import BankOptimalPolicy

    t0 = time.perf_counter()
    teacher = BankOptimalPolicy(env_config(venv), settings.n_targets)
    t_teacher = time.perf_counter() - t0
    demos = collect_demonstrations(venv, teacher, settings.steps)
    t_collect = time.perf_counter() - t0 - t_teacher
    keep = settings.steps // 2  # the second half's returns are cut short by the rollout's end
    returns = discounted_returns(demos.rewards, demos.dones, float(model.gamma))[:keep]
    dim = demos.obs.shape[-1]
    x = torch.as_tensor(_normalized(venv, demos.obs[:keep].reshape(-1, dim)))
    a = torch.as_tensor(demos.actions[:keep].reshape(-1, 1))
    g = torch.as_tensor(returns.reshape(-1, 1).astype(np.float32))
    approach_kept = torch.as_tensor(~demos.holding[:keep].reshape(-1))
    policy = model.policy
    generator = torch.Generator().manual_seed(int(seed))
    optimizer = torch.optim.Adam(policy.parameters(), lr=settings.learning_rate)
    losses: list[float] = []
    for _ in range(settings.epochs):
        order = torch.randperm(x.shape[0], generator=generator)
        total, batches = 0.0, 0
        for start in range(0, x.shape[0], settings.batch_size):
            idx = order[start : start + settings.batch_size]
            if settings.clone_hold:  # one forward pass for both losses
                clone, latent_vf = cloning_loss(policy, x[idx], a[idx], settings.margin)
            else:  # the policy on the approach states, the value on all
                clone_idx = idx[approach_kept[idx]]
                clone = cloning_loss(policy, x[clone_idx], a[clone_idx], settings.margin)[0]
                latent_vf = policy.mlp_extractor(policy.extract_features(x[idx]))[1]
            value = ((policy.value_net(latent_vf) - g[idx]) ** 2).mean()
            loss = clone + 0.5 * value
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total, batches = total + float(clone.detach()), batches + 1
        losses.append(round(total / max(batches, 1), 6))
    if settings.log_std is not None and not _categorical(policy):  # a Gaussian head's sigma
        with torch.no_grad():
            policy.log_std.fill_(settings.log_std)
    record = {
        "teacher": f"agents.policies.optimal.BankOptimalPolicy(n_targets={settings.n_targets})",
        "settings": settings.to_json(),
        "env_steps": int(demos.actions.size),
        "warm_start_samples": int(x.shape[0]),
        "full_charge_share": float(np.mean(_charge(teacher, demos.actions) >= FULL_CHARGE)),
        "holding_share": float(np.mean(demos.holding)),
        "warm_start_cloning_loss": losses,
        "teacher_setup_s": round(t_teacher, 1),
        "collect_s": round(t_collect, 1),
        "wall_time_s": round(time.perf_counter() - t0, 1),
    }
    from lorentz_gym.physics import distance
    from lorentz_gym.task import OBS_DIM, decode_observation

    # the env's distance to the target, from the observation (the rate as observed, clipped at max_rate)
    theta, rate, target = decode_observation(demos.obs.reshape(-1, dim)[:, :OBS_DIM], 1.0)
    approach = ~demos.holding.reshape(-1) & (distance(theta, rate, target, 1.0) >= settings.aux_min_distance)
    record["cloning_samples"] = int(approach.sum()) if settings.aux_steps else 0
    if settings.aux_steps == 0:
        return record, None
    flat = demos.obs.reshape(-1, dim)[approach]
    return record, CloningCallback(venv, flat, demos.actions.reshape(-1, 1)[approach], settings, seed)


def cloning_learning_rate(settings: ImitationSettings, num_timesteps: int, total_timesteps: int) -> float:
    """The cloning's learning rate after ``num_timesteps`` of a ``total_timesteps`` run: ``settings.learning_rate``
    falling linearly to 0 at ``settings.aux_fraction`` of the run, 0 from there on."""
    horizon = max(settings.aux_fraction * total_timesteps, 1.0)
    return settings.learning_rate * max(0.0, 1.0 - num_timesteps / horizon)


class CloningCallback(BaseCallback):
    """Cloning steps beside PPO (module docstring, step 3): after every update, ``settings.aux_steps`` minibatches
    of :func:`cloning_loss` on the demonstrations (raw inputs ``obs``, normalized with the VecEnv's current
    statistics; teacher ``actions``), by an Adam of its own at ``settings.learning_rate`` times the share still to
    go of the run's first ``settings.aux_fraction``. ``steps_taken`` counts them."""

    def __init__(self, venv: Any, obs: np.ndarray, actions: np.ndarray, settings: ImitationSettings, seed: int):
        import torch

        super().__init__()
        self.venv, self.obs, self.settings = venv, obs, settings
        self.actions = torch.as_tensor(np.asarray(actions, dtype=np.float32))
        self.generator = torch.Generator().manual_seed(int(seed) + 1)
        self.optimizer: Any = None
        self.total = 0
        self.steps_taken = 0
        self._updates_seen = -1

    def _on_training_start(self) -> None:
        self.total = int(self.locals.get("total_timesteps", 0)) or int(self.model._total_timesteps)

    def _on_step(self) -> bool:
        return True

    def _on_rollout_start(self) -> None:
        # called before every rollout: from the second on, right after a PPO update
        self._updates_seen += 1
        if self._updates_seen == 0:
            return
        import torch

        rate = cloning_learning_rate(self.settings, self.model.num_timesteps, self.total)
        if rate <= 0.0:
            return
        policy = self.model.policy
        if self.optimizer is None:
            self.optimizer = torch.optim.Adam(policy.parameters(), lr=self.settings.learning_rate)
        for group in self.optimizer.param_groups:
            group["lr"] = rate
        n = self.actions.shape[0]
        batch = min(self.settings.batch_size, n)
        for _ in range(self.settings.aux_steps):
            idx = torch.randint(0, n, (batch,), generator=self.generator)
            x = torch.as_tensor(_normalized(self.venv, self.obs[idx.numpy()]))
            loss, _ = cloning_loss(policy, x, self.actions[idx], self.settings.margin)
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
            self.steps_taken += 1
