"""Speed-ups of SB3's training that leave it bit-identical: a rollout buffer that gathers its minibatches
by torch, not numpy (PPO and A2C), and torch.distributions without argument checks.

SB3's :class:`~stable_baselines3.common.buffers.RolloutBuffer` builds every minibatch by numpy fancy
indexing of six arrays followed by a ``torch.tensor`` copy of each. For the few-pass PPO recipes
(512 envs x 32 steps, minibatch 2 048) that is several percent of the update's CPU time.
:class:`TorchIndexedRolloutBuffer` converts each flattened array to a tensor once per update
(``torch.from_numpy``: no copy) and gathers each minibatch by torch indexing. The samples are the same
float32 values in the same order (the permutation is still ``np.random.permutation`` of SB3's
``get``), so training is bit-identical to SB3's buffer. :func:`unvalidated_distributions` skips
torch's checks of the action distributions' parameters and samples, which do not change a value.

``agents.train`` passes the buffer to PPO and A2C as ``rollout_buffer_class`` unless the hyperparameters
name one (:func:`trainer_algo_defaults`) and runs ``model.learn`` inside :func:`unvalidated_distributions`;
``tests/test_sb3_speedups.py`` checks that both leave the trained parameters bit-identical.
"""

from __future__ import annotations

from collections.abc import Generator
from contextlib import contextmanager
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.type_aliases import RolloutBufferSamples

__all__ = ["TorchIndexedRolloutBuffer", "trainer_algo_defaults", "unvalidated_distributions"]

#: the buffer fields a minibatch holds, in :class:`RolloutBufferSamples` order
_FIELDS = ("observations", "actions", "values", "log_probs", "advantages", "returns")


class TorchIndexedRolloutBuffer(RolloutBuffer):
    """:class:`RolloutBuffer` whose minibatches are torch gathers from one tensor per field (see the module
    docstring); Box and Discrete observation spaces only, as SB3's own (non-dict) buffer."""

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
        start = 0
        while start < n:
            yield self._get_samples(indices[start : start + batch_size])
            start += batch_size

    def _get_samples(self, batch_inds: np.ndarray, env: Any = None) -> RolloutBufferSamples:
        """The samples ``batch_inds`` of every field (``env``, SB3's VecNormalize hook, is unused as in SB3)."""
        idx = torch.from_numpy(np.asarray(batch_inds, dtype=np.int64)).to(self.device)
        t = self._tensors
        return RolloutBufferSamples(
            t["observations"][idx],
            t["actions"][idx],
            t["values"][idx].flatten(),
            t["log_probs"][idx].flatten(),
            t["advantages"][idx].flatten(),
            t["returns"][idx].flatten(),
        )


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
