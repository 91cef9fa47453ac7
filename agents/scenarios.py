"""Scenario files: the start states and targets that evaluations and benchmarks run on.

A scenario file is JSON::

    {"scenarios": [{"name": "paper", "theta": 3.14159, "theta_dot": 0.0015, "target": 5.23599}, ...]}

with ``theta`` (rad), ``theta_dot`` (rad/s) and ``target`` (rad) the reset options of
``LorentzPendulum-v0`` and ``name`` a unique, non-empty string. Extra keys (at the top level and
in each scenario, e.g. ``"kind"`` or ``"rate"`` = theta_dot / omega0) are allowed and ignored.
:func:`load_scenarios` / :func:`validate_scenarios` reject anything else with a ``ValueError`` that
names the file, the scenario and the key.

Bounds (:func:`validate_scenarios`): ``|theta| <= 1e6`` and ``|target| <= 1e6`` rad (the env reduces
angles mod 2 pi; beyond 1e6 rad a float64 angle has lost ~1e-10 rad, and absurd values such as 1e154
would reach the results as non-JSON numbers), and ``|theta_dot| <= max_rate * omega0`` of the env the
scenarios run in (default ``6 * omega0 = 8.1e-3`` rad/s: a faster start is a tumble before the first
step).

Suites (see :func:`standard_suite`) are built here and written by the generator verb
``lorentz-gym scenarios``; the random draws come from the env's own ``reset`` (its default start
and target distribution), so ``env.reset(seed=S)`` followed by ``env.reset()`` reproduces them.
The shipped suites are package data, ``agents/scenarios_data/<name>.json``, read through
:mod:`importlib.resources` (so an installed wheel finds them): wherever a scenario file is taken,
the bare name ``"standard"`` or ``"quick"`` means the shipped suite (write ``./standard`` for a file
of that name in the working directory).
"""

from __future__ import annotations

import importlib.resources
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "PAPER_SCENARIO",
    "MAX_ABS_ANGLE",
    "REQUIRED_KEYS",
    "STANDARD_SEED",
    "SUITES",
    "SUITE_NAMES",
    "Scenario",
    "draw_scenarios",
    "hard_scenarios",
    "load_scenarios",
    "max_abs_theta_dot",
    "quick_suite",
    "scenario_source",
    "save_scenarios",
    "scenarios_to_json",
    "standard_suite",
    "validate_scenarios",
]

#: Keys every scenario must have.
REQUIRED_KEYS = ("name", "theta", "theta_dot", "target")

#: The published seed of the standard suite's random draws (the paper's year).
STANDARD_SEED = 2012

#: Bound on ``|theta|`` and ``|target|`` in a scenario, rad.
MAX_ABS_ANGLE = 1e6

#: The shipped suites (package data under ``agents/scenarios_data/``), by name.
SUITE_NAMES = ("standard", "quick")
_SUITE_PACKAGE, _SUITE_DIR = "agents", "scenarios_data"


@dataclass(frozen=True)
class Scenario:
    """One evaluation episode's start and target.

    Attributes:
        name: unique label (episodes are reported under it).
        theta: initial pitch angle, rad.
        theta_dot: initial pitch rate, rad/s.
        target: target pitch angle, rad (the target state is (target, 0)).
        kind: free-form group label ("paper", "hard", "draw", ...); not part of the format's contract.
    """

    name: str
    theta: float
    theta_dot: float
    target: float
    kind: str = ""

    def reset_options(self) -> dict[str, float]:
        """The env's ``reset(options=...)`` for this scenario."""
        return {"theta": self.theta, "theta_dot": self.theta_dot, "target": self.target}


def _omega0(env_kwargs: Mapping[str, Any] | None = None) -> float:
    from lorentz_gym.config import EnvConfig

    return EnvConfig.from_kwargs(**dict(env_kwargs or {})).omega0


def max_abs_theta_dot(env_kwargs: Mapping[str, Any] | None = None) -> float:
    """The bound on a scenario's ``|theta_dot|`` (rad/s): ``max_rate * omega0`` of the env of ``env_kwargs``."""
    from lorentz_gym.config import EnvConfig

    kw = {k: v for k, v in dict(env_kwargs or {}).items() if k not in ("backend", "render_mode")}
    cfg = EnvConfig.from_kwargs(**kw)
    return float(cfg.max_rate * cfg.omega0)


#: The paper's manoeuvre (section 5.4): from (pi, 0.0015 rad/s) to the attitude 5 pi / 3.
PAPER_SCENARIO = Scenario("paper", math.pi, 0.0015, 5.0 * math.pi / 3.0, "paper")


# -- validation ---------------------------------------------------------------------------------
def _label(i: int, entry: Any) -> str:
    name = entry.get("name") if isinstance(entry, Mapping) else None
    return f"scenario #{i} ({name!r})" if isinstance(name, str) and name else f"scenario #{i}"


def validate_scenarios(data: Any, source: str = "<scenarios>", max_theta_dot: float | None = None) -> list[Scenario]:
    """Check a parsed scenario document and return its scenarios, in order.

    ``data`` is ``{"scenarios": [...]}`` (or the bare list). Raises ``ValueError`` naming ``source``,
    the scenario (index and name) and the offending key for: a missing key, a non-finite or
    non-numeric ``theta``/``theta_dot``/``target``, a value out of bounds (``|theta|``, ``|target|``
    above :data:`MAX_ABS_ANGLE` rad, ``|theta_dot|`` above ``max_theta_dot`` rad/s, default
    :func:`max_abs_theta_dot` of the default env), an empty or non-string ``name``, a duplicate name,
    or an empty list.
    """
    if max_theta_dot is None:
        max_theta_dot = max_abs_theta_dot()
    bounds = {"theta": MAX_ABS_ANGLE, "theta_dot": float(max_theta_dot), "target": MAX_ABS_ANGLE}
    if isinstance(data, Mapping):
        if "scenarios" not in data:
            raise ValueError(f"{source}: missing top-level key 'scenarios' (expected {{'scenarios': [...]}})")
        entries = data["scenarios"]
    else:
        entries = data
    if isinstance(entries, (str, bytes)) or not isinstance(entries, Sequence):
        raise ValueError(f"{source}: 'scenarios' must be a list of objects, got {type(entries).__name__}")
    if len(entries) == 0:
        raise ValueError(f"{source}: 'scenarios' is empty; need at least one scenario")
    out: list[Scenario] = []
    seen: dict[str, int] = {}
    for i, entry in enumerate(entries):
        label = _label(i, entry)
        if not isinstance(entry, Mapping):
            raise ValueError(f"{source}: {label} must be an object with keys {list(REQUIRED_KEYS)}, got {entry!r}")
        for key in REQUIRED_KEYS:
            if key not in entry:
                raise ValueError(f"{source}: {label} is missing key {key!r} (required: {list(REQUIRED_KEYS)})")
        name = entry["name"]
        if not isinstance(name, str) or not name.strip():
            raise ValueError(f"{source}: {label}: key 'name' must be a non-empty string, got {name!r}")
        if name in seen:
            raise ValueError(f"{source}: {label}: key 'name' duplicates scenario #{seen[name]} ({name!r})")
        seen[name] = i
        values = {}
        for key, unit in (("theta", "rad"), ("theta_dot", "rad/s"), ("target", "rad")):
            v = entry[key]
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"{source}: {label}: key {key!r} must be a real number ({unit}), got {v!r}")
            try:
                x = float(v)
            except OverflowError:  # a JSON integer beyond float range
                x = math.inf
            if not math.isfinite(x):
                raise ValueError(f"{source}: {label}: key {key!r} must be finite ({unit}), got {v!r}")
            if abs(x) > bounds[key]:
                what = "max_rate * omega0 of the env" if key == "theta_dot" else "the angle bound"
                raise ValueError(
                    f"{source}: {label}: key {key!r} = {x!r} is out of range: |{key}| <= {bounds[key]:.6g} {unit} "
                    f"({what})"
                )
            values[key] = x
        kind = entry.get("kind", "")
        out.append(Scenario(name, values["theta"], values["theta_dot"], values["target"], str(kind)))
    return out


def _is_suite_name(spec: str | Path) -> bool:
    return isinstance(spec, str) and spec in SUITE_NAMES


def scenario_source(spec: str | Path) -> str:
    """How results name the scenarios of ``spec``: the path as given, or ``agents/scenarios_data/<name>.json``."""
    return f"{_SUITE_PACKAGE}/{_SUITE_DIR}/{spec}.json" if _is_suite_name(spec) else str(spec)


def _read_bytes(spec: str | Path) -> bytes:
    if _is_suite_name(spec):
        return importlib.resources.files(_SUITE_PACKAGE).joinpath(_SUITE_DIR, f"{spec}.json").read_bytes()
    return Path(spec).read_bytes()


def load_scenarios(path: str | Path, max_theta_dot: float | None = None) -> list[Scenario]:
    """Read and validate a scenario file, or a shipped suite by name (:data:`SUITE_NAMES`).

    JSON in UTF-8; ``NaN``/``Infinity`` literals parse and are then rejected. Every failure (missing,
    unreadable, not UTF-8, not JSON, invalid) is a ``ValueError`` naming the file. ``max_theta_dot``
    (rad/s): see :func:`validate_scenarios`.
    """
    source = scenario_source(path)
    try:
        raw = _read_bytes(path)
    except OSError as exc:
        raise ValueError(f"scenario file {source!r} cannot be read: {exc}") from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"scenario file {source!r} is not UTF-8 text: {exc}") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"scenario file {source!r} is not valid JSON: {exc}") from exc
    except RecursionError as exc:
        raise ValueError(f"scenario file {source!r} is nested too deeply to parse") from exc
    return validate_scenarios(data, source=source, max_theta_dot=max_theta_dot)


def scenarios_to_json(
    scenarios: Sequence[Scenario], meta: Mapping[str, Any] | None = None, omega0: float | None = None
) -> dict[str, Any]:
    """The JSON document for ``scenarios``; ``meta`` goes under ``"generator"``.

    With ``omega0`` (rad/s), each scenario also carries ``"rate"`` = theta_dot / omega0 (informative only).
    """
    rows = []
    for s in scenarios:
        row: dict[str, Any] = {"name": s.name, "theta": s.theta, "theta_dot": s.theta_dot, "target": s.target}
        if s.kind:
            row["kind"] = s.kind
        if omega0 is not None:
            row["rate"] = s.theta_dot / omega0
        rows.append(row)
    doc: dict[str, Any] = {}
    if meta:
        doc["generator"] = dict(meta)
    doc["scenarios"] = rows
    return doc


def save_scenarios(
    path: str | Path,
    scenarios: Sequence[Scenario],
    meta: Mapping[str, Any] | None = None,
    omega0: float | None = None,
) -> Path:
    """Write a scenario file (validated first, so a written file always loads)."""
    doc = scenarios_to_json(scenarios, meta, omega0)
    validate_scenarios(doc, source=str(path), max_theta_dot=math.inf)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n")
    return path


# -- generators -----------------------------------------------------------------------------------
def draw_scenarios(
    n: int, seed: int, env_kwargs: Mapping[str, Any] | None = None, prefix: str = "draw"
) -> list[Scenario]:
    """``n`` scenarios drawn from the env's default start and target distribution.

    The draws are the env's own: ``env.reset(seed=seed)`` then ``env.reset()`` ``n - 1`` times,
    i.e. theta ~ U[0, 2 pi), theta_dot ~ U[-2 omega0, 2 omega0], target ~ U[0, 2 pi) (or the
    ``target`` env kwarg). Names are ``f"{prefix}-{i:03d}"``.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    import gymnasium as gym

    import lorentz_gym  # noqa: F401  (registers the env)

    env = gym.make("LorentzPendulum-v0", **dict(env_kwargs or {}))
    out = []
    for i in range(int(n)):
        _, info = env.reset(seed=int(seed) if i == 0 else None)
        out.append(Scenario(f"{prefix}-{i:03d}", info["theta"], info["theta_dot"], info["target"], "draw"))
    env.close()
    return out


def hard_scenarios(omega0: float | None = None) -> list[Scenario]:
    """The hand-picked hard cases of the standard suite (the paper's case not included).

    * targets at and near 0, pi/2 and pi (and 3 pi/2), where the Lorentz torque (prop. to sin theta)
      vanishes or the target's alpha* = -2 cos(theta*) is 0 or at the edge of the levels;
    * starts at and near the equilibria theta_dot = 0 at theta in {0, pi}, which no alpha can leave
      exactly (those two are infeasible for every policy: the optimal policy reports them so);
    * high initial rates, 3.5 to 5.5 omega0 (the default draw stays within 2 omega0; the env
      terminates above 6 omega0).

    ``omega0`` (rad/s) defaults to the paper's parameters'.
    """
    w = _omega0() if omega0 is None else float(omega0)
    pi = math.pi
    eps = 0.05  # rad: "near" a special attitude
    rows = [
        # targets at and near 0, pi/2, pi, 3pi/2
        ("target-0", 2.0, 0.5 * w, 0.0),
        ("target-near-0+", 4.0, -0.5 * w, eps),
        ("target-near-0-", 1.0, 1.0 * w, 2 * pi - eps),
        ("target-pi/2", pi, 1.0 * w, pi / 2),
        ("target-near-pi/2", 5.0, 0.0, pi / 2 + eps),
        ("target-pi", 0.5, 1.5 * w, pi),
        ("target-near-pi", 4.5, -1.0 * w, pi - eps),
        ("target-3pi/2", 0.3, -0.3 * w, 3 * pi / 2),
        # starts at and near the uncontrollable equilibria (theta_dot = 0 at theta = 0 or pi)
        ("start-at-0", 0.0, 0.0, 5 * pi / 3),
        ("start-at-pi", pi, 0.0, pi / 3),
        ("start-near-0", 0.01, 0.0, 2 * pi / 3),
        ("start-near-0-rate", 0.0, 0.01 * w, 4 * pi / 3),
        ("start-near-pi", pi + 0.01, 0.0, pi / 4),
        ("start-near-pi-rate", pi, -0.01 * w, 5 * pi / 3),
        # high initial rates
        ("rate-high+", 1.0, 3.5 * w, 5 * pi / 3),
        ("rate-high-", 3.0, -4.0 * w, pi / 3),
        ("rate-very-high+", 5.0, 5.0 * w, 2 * pi / 3),
        ("rate-very-high-", 2.5, -5.5 * w, 4 * pi / 3),
    ]
    return [Scenario(name, float(th), float(thd), float(tg), "hard") for name, th, thd, tg in rows]


def standard_suite(seed: int = STANDARD_SEED, n_draws: int = 100) -> list[Scenario]:
    """The standard benchmark suite: the paper's case, the hard cases, then ``n_draws`` default draws."""
    return [PAPER_SCENARIO, *hard_scenarios(), *draw_scenarios(n_draws, seed)]


def quick_suite(seed: int = STANDARD_SEED, n_draws: int = 10) -> list[Scenario]:
    """A subset of the standard suite for the quick benchmark (``make demo``).

    The paper's case, one hard case of each family and the first ``n_draws`` draws of the standard
    suite (same seed, so these are exactly the standard suite's first draws).
    """
    pick = {"target-pi/2", "target-near-0-", "start-near-pi", "start-at-0", "rate-high+"}
    return [PAPER_SCENARIO, *[s for s in hard_scenarios() if s.name in pick], *draw_scenarios(n_draws, seed)]


#: Named suites of the generator verb.
SUITES = {"standard": standard_suite, "quick": quick_suite}
