"""Helpers shared by the verbs: env kwargs from the command line, bounded counts."""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

__all__ = ["MAX_EPISODES", "MAX_EPISODE_STEPS", "check_count", "parse_env_kwargs", "valid_env_kwargs"]

#: the most episodes one ``evaluate --n`` (or ``scenarios --n``) runs: 1e5 episodes of 400 steps are
#: 4e7 env steps (about an hour with the analytic policies) and ~25 MB of results JSON; split larger
#: studies into several seeded runs
MAX_EPISODES = 100_000

#: the longest episode ``evaluate --max-episode-steps`` runs: 20 000 steps (a week of simulated time at
#: dt = 30 s, 50x the registered 400); the per-step record of a batch of 128 episodes then stays
#: under ~0.6 GB
MAX_EPISODE_STEPS = 20_000


def valid_env_kwargs() -> tuple[str, ...]:
    """The keyword arguments ``LorentzPendulum-v0`` accepts (its config's, plus ``backend``, ``render_mode``)."""
    import dataclasses

    from lorentz_gym.config import EnvConfig

    return (*(f.name for f in dataclasses.fields(EnvConfig)), "backend", "render_mode")


def json_object(text: str, flag: str, expected: str = "a JSON object") -> dict[str, Any]:
    """``text`` parsed as a JSON object; ``ValueError`` "``flag`` must be ``expected``, got ..." otherwise."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{flag} must be {expected}, got {text!r}: {exc}") from exc
    if not isinstance(value, dict):
        raise ValueError(f"{flag} must be {expected}, got {text!r}")
    return value


def parse_env_kwargs(text: str, flag: str = "--env-kwargs", extra: Sequence[str] = ()) -> dict[str, Any]:
    """A JSON object of env kwargs from the command line; ``ValueError`` naming ``flag`` otherwise.

    Unknown keys are rejected with the list of valid ones (before any work is done); ``extra``
    names keys valid beyond v0's (another env's, e.g. ``LorentzDumbbell3D-v0``'s ``dipole_tilt``).
    """
    value = json_object(text, flag)
    valid = (*valid_env_kwargs(), *extra)
    unknown = sorted(k for k in value if k not in valid)
    if unknown:
        raise ValueError(f"{flag}: unknown key(s) {unknown}; valid keys: {list(valid)}")
    return value


def check_count(n: int | None, flag: str, limit: int = MAX_EPISODES) -> None:
    """``ValueError`` naming ``flag`` unless ``1 <= n <= limit`` (None passes)."""
    if n is not None and not 1 <= n <= limit:
        raise ValueError(f"{flag} must be between 1 and {limit:,} (got {n:,})")
