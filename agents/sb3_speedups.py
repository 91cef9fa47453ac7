"""Speed-ups of SB3's training that leave it bit-identical: a rollout buffer that gathers its minibatches
by torch, not numpy (PPO and A2C), torch.distributions without argument checks, and SB3's episode
statistics read from the ended envs' infos only.

SB3's :class:`~stable_baselines3.common.buffers.RolloutBuffer` builds every minibatch by numpy fancy
indexing of six arrays followed by a ``torch.tensor`` copy of each. For the few-pass PPO recipes
(512 envs x 32 steps, minibatch 2 048) that is several percent of the update's CPU time.
:class:`TorchIndexedRolloutBuffer` converts each flattened array to a tensor once per update
(``torch.from_numpy``: no copy), gathers each field once per epoch in the permutation's order
(``index_select``) and hands out the minibatches as slices of that. The samples are the same float32
values in the same order (the permutation is still ``np.random.permutation`` of SB3's ``get``), so
training is bit-identical to SB3's buffer. :func:`unvalidated_distributions` skips torch's checks of the
action distributions' parameters and samples, which do not change a value. :func:`done_only_info_buffer`
skips SB3's per-step look into every env's info for the one or two envs that ended.

``agents.train.make_model`` passes the buffer to PPO and A2C as ``rollout_buffer_class`` unless the
hyperparameters name one (:func:`trainer_algo_defaults`), and every trainer runs ``model.learn`` inside
:func:`learning_speedups` (the other two); ``tests/test_sb3_speedups.py`` checks that together they leave
the trained parameters, the logged episode statistics and the saved model bit-identical.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Generator
from contextlib import contextmanager
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.type_aliases import RolloutBufferSamples

__all__ = [
    "TorchIndexedRolloutBuffer",
    "done_only_info_buffer",
    "learning_speedups",
    "trainer_algo_defaults",
    "unvalidated_distributions",
]

#: the buffer fields a minibatch holds, in :class:`RolloutBufferSamples` order
_FIELDS = ("observations", "actions", "values", "log_probs", "advantages", "returns")


class TorchIndexedRolloutBuffer(RolloutBuffer):
    """:class:`RolloutBuffer` whose minibatches are slices of one torch gather per field and epoch (see the module
    docstring); Box and Discrete observation spaces only, as SB3's own (non-dict) buffer. SB3's ``_get_samples``
    (numpy indexing) is inherited unchanged and still valid on the flattened arrays."""

    _tensors: dict[str, torch.Tensor]

    def get(self, batch_size: int | None = None) -> Generator[RolloutBufferSamples, None, None]:
        """SB3's ``get``: a fresh permutation of all samples, cut into ``batch_size`` minibatches
        (all of them at once for ``None``)."""
        assert self.full, ""
        n = self.buffer_size * self.n_envs
        indices = np.random.permutation(n)
        if not self.generator_ready:
            for name in _FIELDS:
                self.__dict__[name] = self.swap_and_flatten(self.__dict__[name])
            tensors = {name: torch.from_numpy(np.ascontiguousarray(self.__dict__[name])) for name in _FIELDS}
            tensors["actions"] = tensors["actions"].to(torch.float32)  # SB3's cast (a copy only if not float32)
            self._tensors = {name: t.to(self.device) for name, t in tensors.items()}
            self.generator_ready = True
        if batch_size is None:
            batch_size = n
        # one gather per field and epoch in the permutation's order; the minibatches are its slices (views)
        idx = torch.from_numpy(indices.astype(np.int64, copy=False)).to(self.device)
        shuffled = [self._tensors[name].index_select(0, idx) for name in _FIELDS]
        start = 0
        while start < n:
            obs, actions, values, log_probs, advantages, returns = (t[start : start + batch_size] for t in shuffled)
            yield RolloutBufferSamples(
                obs, actions, values.flatten(), log_probs.flatten(), advantages.flatten(), returns.flatten()
            )
            start += batch_size


def trainer_algo_defaults(algo: str) -> dict[str, Any]:
    """Constructor keyword arguments ``agents.train`` gives ``algo`` unless its hyperparameters set them:
    :class:`TorchIndexedRolloutBuffer` for the on-policy algorithms (PPO, A2C), nothing for the others."""
    return {"rollout_buffer_class": TorchIndexedRolloutBuffer} if algo in ("ppo", "a2c") else {}


@contextmanager
def unvalidated_distributions() -> Generator[None, None, None]:
    """torch.distributions without argument validation inside the block (restored after).

    SB3 builds a ``Normal`` or ``Categorical`` for every rollout step and every minibatch; torch checks
    their parameters and every sample each time (the default, ``__debug__``), a few percent of a few-pass
    PPO update. The values are the same with and without the checks. A NaN in the policy still stops
    training: the env raises on a non-finite continuous action and ``torch.multinomial`` on NaN
    probabilities."""
    before = torch.distributions.Distribution._validate_args
    torch.distributions.Distribution.set_default_validate_args(False)
    try:
        yield
    finally:
        torch.distributions.Distribution.set_default_validate_args(before)


def _sb3_update_info_buffer(model: Any) -> Callable[..., None]:
    """The ``_update_info_buffer`` that ``model``'s class inherits or defines (not this module's)."""
    for klass in type(model).__mro__:
        method = klass.__dict__.get("_update_info_buffer")
        if method is not None and not getattr(method, "_done_only", False):
            return method
    raise AttributeError(f"{type(model).__name__} has no _update_info_buffer")


def _update_info_buffer_done_only(self: Any, infos: list[dict[str, Any]], dones: np.ndarray | None = None) -> None:
    """SB3's ``BaseAlgorithm._update_info_buffer`` over the ended envs only (see :func:`done_only_info_buffer`)."""
    if dones is None:  # no done flags to go by: SB3's own loop over every info
        _sb3_update_info_buffer(self)(self, infos, dones)
        return
    assert self.ep_info_buffer is not None
    assert self.ep_success_buffer is not None
    for idx in np.flatnonzero(dones).tolist():
        info = infos[idx]
        maybe_ep_info = info.get("episode")
        maybe_is_success = info.get("is_success")
        if maybe_ep_info is not None:
            self.ep_info_buffer.extend([maybe_ep_info])
        if maybe_is_success is not None:
            self.ep_success_buffer.append(maybe_is_success)


_update_info_buffer_done_only._done_only = True  # type: ignore[attr-defined]


#: classes whose ``_update_info_buffer`` is swapped now: class -> [open blocks, the class's own attribute or None]
_SWAPPED: dict[type, list[Any]] = {}
_SWAP_LOCK = threading.Lock()


@contextmanager
def done_only_info_buffer(model: Any) -> Generator[None, None, None]:
    """``model``'s episode-statistics update reads the infos of the ended envs only, inside the block.

    SB3 looks at every env's info after every step for a monitor's ``"episode"`` entry and, where the env
    ended, its ``"is_success"``; at 512 envs that is 512 pairs of dict lookups per step for the one or two
    envs that ended. ``VecMonitor`` and ``Monitor`` (the monitors of ``agents.train``'s training envs) write
    ``"episode"`` only into the info of an env that ended, so reading only those infos fills
    ``ep_info_buffer`` and ``ep_success_buffer`` with the same entries in the same order; they feed SB3's
    logged episode statistics only, never a gradient.

    The method is replaced on the model's class, not on the instance (SB3's ``save`` writes the instance's
    attributes, and a checkpoint saved inside the block must be the same file), so while a block is open every
    instance of that class uses it. Blocks may nest and overlap, in one thread or several: the class gets its
    own method back when the last open block on it closes. A class that defines its own
    ``_update_info_buffer`` (not SB3's) is left alone.
    """
    from stable_baselines3.common.base_class import BaseAlgorithm

    klass = type(model)
    if _sb3_update_info_buffer(model) is not BaseAlgorithm._update_info_buffer:
        yield  # a statistics update of its own: not ours to replace
        return
    with _SWAP_LOCK:
        entry = _SWAPPED.get(klass)
        if entry is None:
            entry = _SWAPPED[klass] = [0, klass.__dict__.get("_update_info_buffer")]
            klass._update_info_buffer = _update_info_buffer_done_only
        entry[0] += 1
    try:
        yield
    finally:
        with _SWAP_LOCK:
            entry[0] -= 1
            if entry[0] == 0:
                del _SWAPPED[klass]
                if entry[1] is None:
                    del klass._update_info_buffer
                else:
                    klass._update_info_buffer = entry[1]


@contextmanager
def learning_speedups(model: Any) -> Generator[None, None, None]:
    """Every speed-up of ``model.learn`` that this module has, inside the block:
    :func:`unvalidated_distributions` and :func:`done_only_info_buffer`. The rollout buffer is a
    constructor argument (:func:`trainer_algo_defaults`)."""
    with unvalidated_distributions(), done_only_info_buffer(model):
        yield
