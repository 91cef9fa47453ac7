"""The optimal-control limit: minimum time to the target by dynamic programming.

Problem. For a target ``theta*`` find, for every state ``(theta, v = theta_dot / omega0)``,
the least number of control periods ``T(theta, v)`` after which the state is in
the target set ``{d <= success_tolerance}`` (``d`` the env's distance), using
the env's own actions (its alpha levels, or a bang-bang set for continuous
alpha, see below), its ``dt`` and ``substeps``, and without tumbling
(``|v| > max_rate`` ends the episode: such transitions are infeasible).

Method. Value iteration on a ``(theta, v)`` grid with semi-Lagrangian
transitions::

    T(s) = 0                                   s in the target set
    T(s) = 1 + min_a  I[T](f(s, a))            otherwise

where ``f(s, a)`` is one control period of the core's batched
:func:`lorentz_gym.physics.rk4_step` from grid node ``s`` with ``alpha = a``
(the same RK4, ``dt`` and ``substeps`` as the env; no second copy of the
dynamics) and ``I[T]`` bilinear interpolation (periodic in theta). The
interpolation weights are computed once into a sparse matrix, so an iteration
is one sparse matrix-vector product. The iteration starts from ``T = 0`` and
rises monotonically to the fixed point; it stops when no value changes by more
than ``1e-3`` periods, or after ``horizon`` iterations, after which values
``>= horizon - 1`` mean "not reachable within the horizon" (reported as ``None``).
The v grid is staggered (no node at ``v = 0``), so no node sits on the
uncontrollable equilibria ``(0, 0)`` and ``(pi, 0)``; those two exact states are
equilibria for every alpha and are reported infeasible (``None``) by :meth:`DPSolution.min_time`.

Continuous alpha. Alpha enters eq. (20) linearly, so a minimum-time control
is bang-bang (``+-alpha_max``) except on singular arcs; the policy uses the
set ``{-alpha_max, alpha*, +alpha_max}`` (alpha* for the singular arc that
rides a separatrix). :func:`bang_bang_check` compares its value function with
that of a fine set of levels (see the README for the measured numbers).

Policy. At an observed state, one-step lookahead on the value function:
``argmin_a I[T](f(s, a))`` with the nominal model; once the state is captured
(``d <= success_tolerance``) the energy-switching policy holds it (its
:class:`~agents.policies.switching.HoldController`, or its pole logic for
targets near 0 and pi).

Cache. Solutions are saved as ``.npz`` under ``$LORENTZ_GYM_CACHE`` (default
``~/.cache/lorentz_gym``), keyed by a SHA-256 hash of everything they depend
on (target, parameters, dt, substeps, alphas, tolerance, max_rate, grid,
horizon, format version). Each file also stores those settings as JSON and is
checked on every read (a readable zip, no pickles, the expected keys, the
settings equal to the ones asked for, ``steps`` of the grid's shape, float32,
finite and within ``[0, horizon]``); a bad entry is logged with its path,
renamed to ``*.npz.bad`` and solved again. A cache folder that cannot be used
(not creatable, a file in the way, not writable) is replaced by a folder under
the system temp dir, with a warning. Writes are atomic (a temp file unique per
process and thread, then ``os.replace``). At most
``$LORENTZ_GYM_CACHE_MAX_ENTRIES`` (default 2000, ~1.6 GB) solutions are kept:
beyond that the least recently written are deleted.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.policies.base import Policy
from agents.policies.disk_hold import SequenceHold, needs_sequence_hold, rate_jump
from agents.policies.switching import EnergySwitchingPolicy
from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import TAYLOR_MAX_OFFSET, distance, rk4_step, wrap_angle
from lorentz_gym.task import equilibrium_alpha

__all__ = [
    "BankOptimalPolicy",
    "DPSolution",
    "OptimalPolicy",
    "TimeToGoTable",
    "bang_bang_check",
    "cache_dir",
    "dp_alphas",
    "solve",
]

TWO_PI = 2.0 * math.pi
_FORMAT = 2  # 2: the settings are stored in the file and checked on read
_LOG = logging.getLogger(__name__)
#: default bound on the number of cached solutions (override: $LORENTZ_GYM_CACHE_MAX_ENTRIES)
CACHE_MAX_ENTRIES = 2000
#: configured cache folder -> the folder actually used (itself, or the temp fallback)
_USABLE: dict[str, Path] = {}


def _configured_cache_dir() -> Path:
    root = os.environ.get("LORENTZ_GYM_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "lorentz_gym")
    return Path(root) / "dp"


def _usable(folder: Path) -> str | None:
    """None when ``folder`` can hold cache files (created if missing), else why not."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-", suffix=".tmp"):
            pass
    except OSError as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


def cache_dir() -> Path:
    """Where solutions are cached: ``$LORENTZ_GYM_CACHE`` or ``~/.cache/lorentz_gym`` (``dp/`` inside).

    When that folder cannot be used (not creatable, a file in the way, not writable), a folder
    ``lorentz_gym-<uid>/dp`` under the system temp dir is used instead, with a warning (once per
    configured folder and process).
    """
    want = _configured_cache_dir()
    got = _USABLE.get(str(want))
    if got is not None and got.is_dir():
        return got
    why = _usable(want)
    got = want
    if why is not None:
        uid = os.getuid() if hasattr(os, "getuid") else "user"
        got = Path(tempfile.gettempdir()) / f"lorentz_gym-{uid}" / "dp"
        msg = f"DP cache folder {str(want)!r} is not usable ({why}); caching in {str(got)!r} instead"
        warnings.warn(msg, RuntimeWarning, stacklevel=2)
        _LOG.warning(msg)
        if _usable(got) is not None:  # no usable folder at all: solutions are not cached
            got = Path(tempfile.mkdtemp(prefix="lorentz_gym-dp-"))
    _USABLE[str(want)] = got
    return got


def dp_alphas(config: EnvConfig, target: float) -> np.ndarray:
    """The action set of the DP: the env's levels (discrete) or ``{-alpha_max, alpha*, +alpha_max}`` (continuous)."""
    if config.action_type == "discrete":
        return np.asarray(config.alpha_levels, dtype=np.float64)
    a_star = float(np.clip(equilibrium_alpha(target), -config.alpha_max, config.alpha_max))
    return np.unique(np.array([-config.alpha_max, a_star, config.alpha_max]))


@dataclass(frozen=True)
class Grid:
    """A (theta, v) grid: ``n_theta`` periodic nodes on [0, 2pi), ``n_v`` staggered nodes on [-max_rate, max_rate]."""

    n_theta: int
    n_v: int
    v_max: float

    @property
    def d_theta(self) -> float:
        return TWO_PI / self.n_theta

    def cache_spec(self) -> list[Any]:
        """What the cache key needs: the sizes and the rate bound."""
        return [self.n_theta, self.n_v, self.v_max]

    @property
    def d_v(self) -> float:
        return 2.0 * self.v_max / self.n_v

    def nodes(self) -> tuple[np.ndarray, np.ndarray]:
        """(theta [rad], v [omega0]) node coordinates, each of shape (n_theta, n_v)."""
        th = np.arange(self.n_theta) * self.d_theta
        v = -self.v_max + (np.arange(self.n_v) + 0.5) * self.d_v
        return np.meshgrid(th, v, indexing="ij")

    def stencil(self, theta: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat node indices and bilinear weights (each ``shape + (4,)``) of points (theta [rad], v [omega0]).

        Periodic in theta; v is clamped to the outermost node rows.
        """
        fi = (np.asarray(theta) % TWO_PI) / self.d_theta
        i0 = np.floor(fi).astype(np.int64)
        a = fi - i0
        i0 %= self.n_theta
        i1 = (i0 + 1) % self.n_theta
        fj = np.clip((np.asarray(v) + self.v_max) / self.d_v - 0.5, 0.0, self.n_v - 1 - 1e-9)
        j0 = np.floor(fj).astype(np.int64)
        b = fj - j0
        j1 = j0 + 1
        n = self.n_v
        idx = np.stack([i0 * n + j0, i1 * n + j0, i0 * n + j1, i1 * n + j1], axis=-1)
        w = np.stack([(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b], axis=-1)
        return idx, w


#: the resolution rule: the target disk ``d <= success_tolerance`` must hold grid nodes, so within
#: ``BAND_HALF_WIDTHS`` tolerances of the target the cells are at most ``tol / THETA_CELLS_PER_TOL`` rad
#: by ``tol / RATE_CELLS_PER_TOL`` omega0 (the default 600 x 400 grid has 4.8 and 1.67 at tol = 0.05)
THETA_CELLS_PER_TOL = 4.5
RATE_CELLS_PER_TOL = 1.6
BAND_HALF_WIDTHS = 6.0
#: ... and at least this far (rad, and omega0 in rate): the last periods of an approach run in the fine band
BAND_MIN_HALF_WIDTH = 0.25
#: rates the uniform part of the v grid covers (omega0); beyond, up to max_rate, cells grow geometrically
RATE_CORE = 6.0
RATE_GROWTH = 1.15
#: the DP's horizon in seconds (600 periods of the default 30 s), and the most periods it may take
HORIZON_SECONDS = 18000.0
MAX_HORIZON = 20000
#: the most grid nodes x actions the solver takes on (about 1 GB of transition matrix)
MAX_ROWS = 12_000_000


@dataclass(frozen=True)
class TensorGrid:
    """A (theta, v) tensor grid with explicit node coordinates: periodic in theta, clamped in v.

    ``theta_nodes`` sorted in [0, 2pi), ``v_nodes`` sorted, symmetric, no node at 0 (staggered);
    ``v_max`` the rate bound (max_rate) beyond which states tumble.
    """

    theta_nodes: np.ndarray
    v_nodes: np.ndarray
    v_max: float

    @property
    def n_theta(self) -> int:
        return int(self.theta_nodes.size)

    @property
    def n_v(self) -> int:
        return int(self.v_nodes.size)

    def cache_spec(self) -> list[Any]:
        """What the cache key needs: the sizes, the bound and a hash of the node coordinates."""
        digest = hashlib.sha256(self.theta_nodes.tobytes() + self.v_nodes.tobytes()).hexdigest()[:16]
        return [self.n_theta, self.n_v, self.v_max, "tensor", digest]

    def nodes(self) -> tuple[np.ndarray, np.ndarray]:
        """(theta [rad], v [omega0]) node coordinates, each of shape (n_theta, n_v)."""
        return np.meshgrid(self.theta_nodes, self.v_nodes, indexing="ij")

    def stencil(self, theta: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Flat node indices and bilinear weights (each ``shape + (4,)``) of points (theta [rad], v [omega0])."""
        tn, vn = self.theta_nodes, self.v_nodes
        th = np.asarray(theta) % TWO_PI
        i1 = np.searchsorted(tn, th, side="right")
        lo = np.where(i1 == 0, tn[-1] - TWO_PI, tn[np.maximum(i1 - 1, 0)])
        hi = np.where(i1 == tn.size, tn[0] + TWO_PI, tn[np.minimum(i1, tn.size - 1)])
        a = np.clip((th - lo) / (hi - lo), 0.0, 1.0)
        i0 = (i1 - 1) % tn.size
        i1 = i1 % tn.size
        vc = np.clip(np.asarray(v), vn[0], vn[-1])
        j0 = np.clip(np.searchsorted(vn, vc, side="right") - 1, 0, vn.size - 2)
        j1 = j0 + 1
        b = np.clip((vc - vn[j0]) / (vn[j1] - vn[j0]), 0.0, 1.0)
        n = vn.size
        idx = np.stack([i0 * n + j0, i1 * n + j0, i0 * n + j1, i1 * n + j1], axis=-1)
        w = np.stack([(1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b], axis=-1)
        return idx, w


def _refined(base: np.ndarray, centre: float, fine: float, half_width: float, period: float | None) -> np.ndarray:
    """``base`` nodes with those within ``half_width`` of ``centre`` replaced by nodes ``fine`` apart.

    The fine nodes are staggered about ``centre`` for rates (``period`` None: no node at the centre,
    which is where the uncontrollable equilibria sit) and centred on it for angles.
    """
    k = int(math.ceil(half_width / fine))
    if period is None:
        band = centre + (np.arange(-k, k) + 0.5) * fine
    else:
        band = centre + np.arange(-k, k + 1) * fine
    reach = (k + 0.5) * fine
    dist = np.abs(base - centre) if period is None else np.abs((base - centre + period / 2) % period - period / 2)
    kept = base[dist > reach]
    nodes = np.concatenate([kept, band if period is None else band % period])
    return np.sort(nodes)


def grid_for(config: EnvConfig, target: float, n_theta: int = 600, n_v: int = 400) -> AnyGrid:
    """The DP grid for ``config`` and ``target``: the uniform ``n_theta x n_v`` grid where it fits, else a tensor grid.

    Fits: the target disk holds nodes (cells at most ``tol / 4.5`` rad by ``tol / 1.6`` omega0, the
    default grid's ratios at the default tolerance) and ``max_rate <= 6``. Otherwise the uniform
    base (``n_theta`` nodes on [0, 2pi), ``n_v`` on ``+-min(max_rate, 6)``) is refined within 6
    tolerances of ``theta*`` and of ``v = 0`` to those cell sizes, and extended beyond 6 omega0 up to
    ``max_rate`` with cells growing by 15 % per node. ``ValueError`` (naming the settings) when the
    grid times the actions would exceed ``MAX_ROWS``.
    """
    tol, v_max = config.success_tolerance, float(config.max_rate)
    core = min(v_max, RATE_CORE)
    h_theta, h_v = TWO_PI / n_theta, 2.0 * core / n_v
    fine_theta, fine_v = tol / THETA_CELLS_PER_TOL, tol / RATE_CELLS_PER_TOL
    n_actions = len(config.alpha_levels) if config.action_type == "discrete" else 3
    if h_theta <= fine_theta and h_v <= fine_v and v_max <= RATE_CORE:
        _check_rows(config, n_theta, n_v, n_theta, n_v, n_actions)
        return Grid(int(n_theta), int(n_v), v_max)
    th = np.arange(n_theta) * h_theta
    v = -core + (np.arange(n_v) + 0.5) * h_v
    if h_theta > fine_theta:
        th = _refined(th, float(target) % TWO_PI, fine_theta, max(BAND_HALF_WIDTHS * tol, BAND_MIN_HALF_WIDTH), TWO_PI)
    if h_v > fine_v:
        v = _refined(v, 0.0, fine_v, min(max(BAND_HALF_WIDTHS * tol, BAND_MIN_HALF_WIDTH), 0.5 * core), None)
    if v_max > core:
        outer, step, edge = [], h_v, core
        while edge < v_max:
            step *= RATE_GROWTH
            edge = min(edge + step, v_max)
            outer.append(edge)
        outer = np.array(outer)
        v = np.concatenate([-outer[::-1], v[(v > -core) & (v < core)], outer])
    _check_rows(config, n_theta, n_v, th.size, v.size, n_actions)
    return TensorGrid(th, v, v_max)


def _check_rows(config: EnvConfig, n_theta: int, n_v: int, nodes_theta: int, nodes_v: int, n_actions: int) -> None:
    """``ValueError`` naming the settings when the grid's node-action transitions exceed ``MAX_ROWS``."""
    rows = nodes_theta * nodes_v * n_actions
    if rows > MAX_ROWS:
        levels = f"{n_actions} alpha levels" if config.action_type == "discrete" else "3 actions"
        raise ValueError(
            f"the optimal policy cannot serve success_tolerance={config.success_tolerance:g} with "
            f"max_rate={config.max_rate:g} and {levels} on a {n_theta} x {n_v} base grid: its DP grid would need "
            f"{nodes_theta} x {nodes_v} nodes x {n_actions} actions = {rows:,} transitions (at most {MAX_ROWS:,}); "
            "use a larger success_tolerance, a smaller max_rate or fewer alpha_levels"
        )


def horizon_for(config: EnvConfig) -> int:
    """The DP horizon in periods: ``HORIZON_SECONDS / dt`` (600 at 30 s), at least 600.

    ``ValueError`` naming ``dt`` when that exceeds ``MAX_HORIZON`` periods.
    """
    periods = max(600, int(math.ceil(HORIZON_SECONDS / config.dt)))
    if periods > MAX_HORIZON:
        raise ValueError(
            f"the optimal policy cannot serve dt={config.dt:g} s: its {HORIZON_SECONDS:g} s horizon would be "
            f"{periods} control periods (at most {MAX_HORIZON}); dt must be >= {HORIZON_SECONDS / MAX_HORIZON:g} s"
        )
    return periods


#: either kind of DP grid
AnyGrid = Grid | TensorGrid


@dataclass
class DPSolution:
    """A solved minimum-time problem for one target.

    Attributes:
        target: theta* (rad).
        alphas: the action set (alpha values).
        grid: the grid.
        steps: minimum number of control periods to the target set at each node, shape (n_theta, n_v);
            ``>= horizon - 1`` means not reachable within the horizon.
        dt: control period (s).
        horizon: the iteration cap (periods).
        iterations: value iterations run; solve_seconds: wall time of the solve (s).
    """

    target: float
    alphas: np.ndarray
    grid: AnyGrid
    steps: np.ndarray
    dt: float
    horizon: int
    iterations: int
    solve_seconds: float

    def interpolate(self, theta: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Bilinear interpolation of ``steps`` at states (theta [rad], v [omega0])."""
        idx, w = self.grid.stencil(theta, v)
        return (self.steps.reshape(-1)[idx] * w).sum(axis=-1)

    def min_time(self, theta: float, theta_dot: float, omega0: float) -> float | None:
        """Minimum time (s) from (theta [rad], theta_dot [rad/s]) to the target set; ``None`` if infeasible.

        Infeasible: the uncontrollable equilibria (theta in {0, pi}, theta_dot = 0),
        rates beyond the grid (tumbling), or not reachable within the horizon.
        """
        v = theta_dot / omega0
        if v == 0.0 and abs(math.sin(theta)) < 1e-12:
            return None
        if abs(v) > self.grid.v_max:
            return None
        k = float(self.interpolate(np.array(theta), np.array(v)))
        if k >= self.horizon - 1:
            return None
        return k * self.dt


def _cache_settings(config: EnvConfig, target: float, alphas: np.ndarray, grid: AnyGrid, horizon: int) -> str:
    """Everything a solution depends on, as canonical JSON (hashed into the file name, stored in the file)."""
    payload = {
        "format": _FORMAT,
        "target": round(float(target) % TWO_PI, 12),
        "alphas": [round(float(a), 12) for a in alphas],
        "params": asdict(config.params),
        "dt": config.dt,
        "substeps": config.substeps,
        "tol": config.success_tolerance,
        "max_rate": config.max_rate,
        "grid": grid.cache_spec(),
        "horizon": horizon,
    }
    return json.dumps(payload, sort_keys=True)


def _cache_key(config: EnvConfig, target: float, alphas: np.ndarray, grid: AnyGrid, horizon: int) -> str:
    settings = _cache_settings(config, target, alphas, grid, horizon)
    return hashlib.sha256(settings.encode()).hexdigest()[:24]


def _check_entry(f: Any, settings: str, grid: AnyGrid, horizon: int) -> tuple[np.ndarray, int, float]:
    """The (steps, iterations, solve_seconds) of an opened cache file; ``ValueError`` saying what is wrong."""
    missing = {"steps", "iterations", "solve_seconds", "settings"} - set(f.files)
    if missing:
        raise ValueError(f"missing arrays {sorted(missing)}")
    stored = f["settings"]
    if stored.shape != () or stored.dtype.kind != "U" or str(stored) != settings:
        raise ValueError("solved for other settings than the ones asked for")
    steps = f["steps"]
    if steps.shape != (grid.n_theta, grid.n_v):
        raise ValueError(f"steps has shape {steps.shape}, expected {(grid.n_theta, grid.n_v)}")
    if steps.dtype != np.float32:
        raise ValueError(f"steps has dtype {steps.dtype}, expected float32")
    if not np.all(np.isfinite(steps)) or steps.min() < 0 or steps.max() > horizon:
        raise ValueError(f"steps holds values outside [0, {horizon}] (or non-finite)")
    iterations, seconds = f["iterations"], f["solve_seconds"]
    if iterations.shape != () or iterations.dtype.kind not in "iu" or not 1 <= int(iterations) <= horizon:
        raise ValueError(f"iterations {iterations!r} is not an integer in [1, {horizon}]")
    if seconds.shape != () or seconds.dtype.kind != "f" or not (math.isfinite(float(seconds)) and seconds >= 0):
        raise ValueError(f"solve_seconds {seconds!r} is not a finite number >= 0")
    return steps, int(iterations), float(seconds)


def _read_cache(path: Path, settings: str, grid: AnyGrid, horizon: int) -> tuple[np.ndarray, int, float] | None:
    """A checked cache entry, or None (absent; or bad: then logged, moved aside to ``*.npz.bad``)."""
    if not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as f:
            return _check_entry(f, settings, grid, horizon)
    except Exception as exc:  # noqa: BLE001 - any unreadable entry (BadZipFile, EOFError, zlib.error, ...) is bad
        bad = path.with_name(path.name + ".bad")
        try:
            os.replace(path, bad)
            where = f"moved to {bad}"
        except OSError:
            path.unlink(missing_ok=True)
            where = "deleted"
        msg = f"bad DP cache entry {path} ({type(exc).__name__}: {exc}); {where}, solving again"
        _LOG.warning(msg)
        warnings.warn(msg, RuntimeWarning, stacklevel=3)
        return None


def _write_cache(path: Path, settings: str, steps: np.ndarray, iterations: int, seconds: float) -> None:
    """Write an entry atomically (temp file unique per process and thread, then ``os.replace``); prune old ones."""
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp.npz")
        with os.fdopen(fd, "wb") as fh:
            np.savez_compressed(
                fh,
                steps=np.asarray(steps, dtype=np.float32),
                iterations=np.int64(iterations),
                solve_seconds=np.float64(seconds),
                settings=np.array(settings),
            )
        os.replace(tmp, path)
        tmp = None
        _prune(path.parent)
    except OSError as exc:  # a read-only cache is not an error
        _LOG.warning("could not write DP cache entry %s: %s", path, exc)
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)


def _prune(folder: Path) -> None:
    """Delete the least recently written entries beyond ``$LORENTZ_GYM_CACHE_MAX_ENTRIES``."""
    try:
        limit = int(os.environ.get("LORENTZ_GYM_CACHE_MAX_ENTRIES", CACHE_MAX_ENTRIES))
    except ValueError:
        limit = CACHE_MAX_ENTRIES
    entries = list(folder.glob("*.npz"))
    if limit < 1 or len(entries) <= limit:
        return
    entries.sort(key=lambda p: p.stat().st_mtime)
    for old in entries[: len(entries) - limit]:
        old.unlink(missing_ok=True)


def solve(
    config: EnvConfig,
    target: float,
    n_theta: int = 600,
    n_v: int = 400,
    horizon: int | None = None,
    alphas: np.ndarray | None = None,
    use_cache: bool = True,
    fit_grid: bool = True,
    solver: str = "auto",
) -> DPSolution:
    """Minimum-time value function for ``target`` (rad) on a ``n_theta x n_v`` grid (cached on disk).

    Args:
        config: the env configuration (nominal parameters, dt, substeps, actions, tolerance, max_rate).
        target: theta* (rad).
        n_theta, n_v: grid size (theta cell ``2pi/n_theta`` rad, v cell ``2 max_rate / n_v`` omega0).
        horizon: iteration cap, control periods (default :func:`horizon_for`: 18000 s, at least 600 periods).
        alphas: action set (default :func:`dp_alphas`).
        use_cache: read/write the on-disk cache.
        fit_grid: refine / extend the grid to the env's tolerance and max_rate (:func:`grid_for`);
            False: exactly the uniform ``n_theta x n_v`` grid.
        solver: ``"numpy"`` (the reference: Jacobi iteration, sparse mat-vecs), ``"numba"`` (compiled
            Gauss-Seidel sweeps, same fixed point; see :func:`_numba_kernel`) or ``"auto"`` (numba when
            installed and the grid has at least ``AUTO_NUMBA_ROWS`` node-action transitions).
            A cached solution is returned whichever solver wrote it (they agree within the 1e-3 stop).
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    horizon = horizon_for(config) if horizon is None else horizon
    for name, value, lo in (("n_theta", n_theta, 8), ("n_v", n_v, 4), ("horizon", horizon, 2)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {value!r}")
    target = float(target) % TWO_PI
    alphas = dp_alphas(config, target) if alphas is None else np.asarray(alphas, dtype=np.float64).reshape(-1)
    grid = (
        grid_for(config, target, int(n_theta), int(n_v))
        if fit_grid
        else Grid(int(n_theta), int(n_v), float(config.max_rate))
    )
    settings = _cache_settings(config, target, alphas, grid, horizon)
    path = cache_dir() / f"{_cache_key(config, target, alphas, grid, horizon)}.npz" if use_cache else None
    if path is not None:
        hit = _read_cache(path, settings, grid, horizon)
        if hit is not None:
            return DPSolution(target, alphas, grid, hit[0], config.dt, horizon, hit[1], hit[2])
    t0 = time.perf_counter()
    steps, iterations = _value_iteration(config, target, alphas, grid, horizon, solver)
    seconds = time.perf_counter() - t0
    sol = DPSolution(target, alphas, grid, steps, config.dt, horizon, iterations, seconds)
    if path is not None:
        _write_cache(path, settings, steps, iterations, seconds)
    return sol


SOLVERS = ("numpy", "numba", "auto")
#: ``solver="auto"`` compiles (numba) from this many node-action transitions (the default grid has 720 k)
AUTO_NUMBA_ROWS = 500_000


def _transitions(
    config: EnvConfig, target: float, alphas: np.ndarray, grid: AnyGrid
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The reference semi-Lagrangian transitions: stencil indices ``(n_a * n, 4)`` int32, weights float32,
    tumbling rows ``(n_a * n,)`` and the target nodes ``(n,)``; rows action-major (row ``a * n + node``).

    Foot points from numpy's :func:`~lorentz_gym.physics.rk4_step` (the core's RK4), stencils from
    :meth:`Grid.stencil` / :meth:`TensorGrid.stencil`.
    """
    omega0 = config.omega0
    th, v = grid.nodes()
    th1, td1 = rk4_step(th[None], v[None] * omega0, alphas[:, None, None], config.R, config.dt, config.substeps)
    v1 = td1 / omega0
    tumble = (np.abs(v1) > config.max_rate).reshape(-1)
    in_target = (distance(th, v * omega0, target, omega0) <= config.success_tolerance).reshape(-1)
    idx, w = grid.stencil(th1, v1)
    return idx.reshape(-1, 4).astype(np.int32), w.reshape(-1, 4).astype(np.float32), tumble, in_target


def _compact_transitions(
    config: EnvConfig, target: float, alphas: np.ndarray, grid: AnyGrid
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The compiled solver's transitions, 12 bytes per node-action instead of 32.

    Rows action-major (row ``a * n + node``): ``base`` int32, the flat index ``i0 * n_v + j0`` of the
    foot point's lower-left node (``-1``: tumbling), and its bilinear fractions ``fa`` (theta) and
    ``fb`` (v) as float32; the other three stencil nodes follow from the grid's layout (``i0 + 1``
    wraps in theta, ``j0 + 1 <= n_v - 1``). Plus the target nodes ``(n,)``. The foot points come
    from :mod:`lorentz_gym.fast`'s compiled RK4 (``rk4_batch_kernel``, the core's formula, with the Taylor
    stage trigonometry where the stage offsets are within ``TAYLOR_MAX_OFFSET``, as the env's kernels do), the
    fractions from the same arithmetic as :meth:`Grid.stencil` / :meth:`TensorGrid.stencil`.
    """
    from lorentz_gym.fast import rk4_batch_kernel

    omega0 = config.omega0
    th, v = grid.nodes()
    m = alphas.size * th.size
    # the Taylor stage trigonometry where every stage offset is small (the bound of
    # lorentz_gym.task.stage_offsets_small, with the grid's largest rate and alpha), else sin/cos directly
    w_max = float(np.abs(v).max()) * omega0 + config.dt * config.R * (2.0 + float(np.abs(alphas).max()))
    taylor = config.dt / config.substeps * w_max <= TAYLOR_MAX_OFFSET
    th1, td1 = rk4_batch_kernel(config.substeps, taylor)(
        np.tile(th.reshape(-1), alphas.size),
        np.tile((v * omega0).reshape(-1), alphas.size),
        np.repeat(alphas, th.size).astype(np.float64),
        config.R,
        config.dt,
    )
    base = np.empty(m, dtype=np.int32)
    fa = np.empty(m, dtype=np.float32)
    fb = np.empty(m, dtype=np.float32)
    uniform, tensor = _stencil_kernels()
    if isinstance(grid, Grid):
        uniform(th1, td1 / omega0, grid.n_theta, grid.n_v, float(grid.v_max), float(config.max_rate), base, fa, fb)
    else:
        tensor(th1, td1 / omega0, grid.theta_nodes, grid.v_nodes, float(config.max_rate), base, fa, fb)
    in_target = (distance(th, v * omega0, target, omega0) <= config.success_tolerance).reshape(-1)
    return base, fa, fb, in_target


_STENCILS: list[Any] = []


def _stencil_kernels() -> tuple[Any, Any]:
    """The compiled compact stencils (uniform grid, tensor grid), compiled once per process (needs numba).

    The same arithmetic as :meth:`Grid.stencil` and :meth:`TensorGrid.stencil`, one foot point at a
    time, writing the lower-left node (``-1`` where ``|v| > max_rate``: tumbling) and the two fractions.
    """
    if _STENCILS:
        return _STENCILS[0]
    import numba

    @numba.njit(cache=False, nogil=True)
    def uniform(theta, v, n_theta, n_v, v_max, max_rate, base, fa, fb):  # pragma: no cover - compiled
        d_theta = TWO_PI / n_theta
        d_v = 2.0 * v_max / n_v
        top = n_v - 1 - 1e-9
        for k in range(theta.size):
            if abs(v[k]) > max_rate:
                base[k] = -1
                fa[k] = 0.0
                fb[k] = 0.0
                continue
            fi = (theta[k] % TWO_PI) / d_theta
            f0 = math.floor(fi)
            i0 = int(f0) % n_theta
            fj = min(max((v[k] + v_max) / d_v - 0.5, 0.0), top)
            j0 = int(math.floor(fj))
            base[k] = i0 * n_v + j0
            fa[k] = fi - f0
            fb[k] = fj - j0

    @numba.njit(cache=False, nogil=True)
    def tensor(theta, v, tn, vn, max_rate, base, fa, fb):  # pragma: no cover - compiled
        nt, nv = tn.size, vn.size
        for k in range(theta.size):
            if abs(v[k]) > max_rate:
                base[k] = -1
                fa[k] = 0.0
                fb[k] = 0.0
                continue
            th = theta[k] % TWO_PI
            i1 = np.searchsorted(tn, th, side="right")
            lo = tn[nt - 1] - TWO_PI if i1 == 0 else tn[i1 - 1]
            hi = tn[0] + TWO_PI if i1 == nt else tn[i1]
            i0 = (i1 - 1) % nt
            vc = min(max(v[k], vn[0]), vn[nv - 1])
            j0 = min(max(np.searchsorted(vn, vc, side="right") - 1, 0), nv - 2)
            base[k] = i0 * nv + j0
            fa[k] = min(max((th - lo) / (hi - lo), 0.0), 1.0)
            fb[k] = min(max((vc - vn[j0]) / (vn[j0 + 1] - vn[j0]), 0.0), 1.0)

    _STENCILS.append((uniform, tensor))
    return uniform, tensor


def _value_iteration(
    config: EnvConfig, target: float, alphas: np.ndarray, grid: AnyGrid, horizon: int, solver: str = "numpy"
) -> tuple[np.ndarray, int]:
    """Minimum periods at every node and the iterations (numpy) or sweeps (numba) it took."""
    if solver == "auto":  # numba where its one-off compilation (seconds) pays: the default grid and up
        big_grid = grid.n_theta * grid.n_v * alphas.size >= AUTO_NUMBA_ROWS
        solver = "numba" if big_grid and _numba_kernel() is not None else "numpy"
    if solver == "numba":
        kernel = _numba_kernel()
        if kernel is None:
            raise ValueError("solver='numba' needs numba (pip install numba); solver='numpy' or 'auto' work without")
        base, fa, fb, in_target = _compact_transitions(config, target, alphas, grid)
        th_nodes, v_nodes = grid.nodes()
        th_nodes, v_nodes = th_nodes[:, 0], v_nodes[0]
        # the sweeps start at the target's theta column (the values spread from there)
        i_start = int(np.argmin(np.abs(wrap_angle(th_nodes - target))))
        steps = np.zeros(grid.n_theta * grid.n_v, dtype=np.float32)
        it = int(
            kernel(
                base,
                fa,
                fb,
                in_target,
                alphas.size,
                grid.n_v,
                v_nodes > 0.0,
                i_start,
                float(horizon),
                steps,
                horizon,
                1e-3,
            )
        )
        return steps.reshape(grid.n_theta, grid.n_v), it
    idx, w, tumble, in_target = _transitions(config, target, alphas, grid)
    return _iterate_numpy(idx, w, tumble, in_target, alphas.size, grid, horizon)


def _iterate_numpy(
    idx: np.ndarray,
    w: np.ndarray,
    tumble: np.ndarray,
    in_target: np.ndarray,
    n_a: int,
    grid: AnyGrid,
    horizon: int,
) -> tuple[np.ndarray, int]:
    """The reference: Jacobi value iteration, one sparse mat-vec per iteration."""
    import scipy.sparse as sp

    n = in_target.size
    # exactly 4 entries per row, already in row order: build the CSR arrays directly
    matrix = sp.csr_matrix((w.reshape(-1), idx.reshape(-1), np.arange(0, 4 * n * n_a + 1, 4)), shape=(n * n_a, n))
    big = float(horizon)
    steps = np.zeros(n, dtype=np.float32)
    it = 0
    while it < horizon:
        it += 1
        q = matrix @ steps
        q[tumble] = big
        new = np.minimum(q.reshape(n_a, n).min(axis=0) + 1.0, big)
        new[in_target] = 0.0
        change = np.abs(new - steps).max()
        steps = new
        if change < 1e-3:
            break
    return steps.reshape(grid.n_theta, grid.n_v), it


_KERNEL: list[Any] = []


def _numba_kernel() -> Any:
    """The compiled Gauss-Seidel kernel, or None without numba (compiled once per process).

    In-place sweeps on the compact transitions of :func:`_compact_transitions`. Each sweep visits the
    nodes in the order the values spread backward in time along ``theta' = v``: first the ``v > 0``
    rows with theta descending, then the ``v < 0`` rows with theta ascending, both cyclically from the
    target's theta column (a node's successor, one period later at ``theta + v dt``, is then mostly
    already updated in the same sweep). Each node's Bellman equation is solved exactly for its own
    value (``T_k = (1 + sum_others w T) / (1 - w_self)``: slow nodes near the equilibria, whose
    successor lies in their own cell, would otherwise rise by one period per sweep). Same fixed point
    as the Jacobi iteration of :func:`_iterate_numpy`; stops when a sweep changes no node by ``tol``.
    """
    if _KERNEL:
        return _KERNEL[0]
    try:
        import numba
    except ImportError:
        _KERNEL.append(None)
        return None

    @numba.njit(cache=False, nogil=True)
    def predecessors(base, n, n_v):  # pragma: no cover - compiled
        # the reverse graph (CSR): for each node, the nodes whose foot-point stencil (any action) holds it
        ptr = np.zeros(n + 1, dtype=np.int64)
        for r in range(base.size):
            k0 = np.int64(base[r])
            if k0 < 0:
                continue
            k1 = k0 + n_v if k0 + n_v < n else k0 + n_v - n
            ptr[k0 + 1] += 1
            ptr[k1 + 1] += 1
            ptr[k0 + 2] += 1
            ptr[k1 + 2] += 1
        for k in range(n):
            ptr[k + 1] += ptr[k]
        fill = ptr[:-1].copy()
        pred = np.empty(ptr[n], dtype=np.int32)
        for r in range(base.size):
            k0 = np.int64(base[r])
            if k0 < 0:
                continue
            k1 = k0 + n_v if k0 + n_v < n else k0 + n_v - n
            node = r % n
            for t in (k0, k1, k0 + 1, k1 + 1):
                pred[fill[t]] = node
                fill[t] += 1
        return ptr, pred

    @numba.njit(cache=False, nogil=True)
    def gauss_seidel(
        base, fa, fb, in_target, n_a, n_v, positive, i_start, big, steps, max_sweeps, tol
    ):  # pragma: no cover
        n = steps.size
        n_theta = n // n_v
        ptr, pred = predecessors(base, n, n_v)
        # a node is re-evaluated only when a node of its stencils changed since its last evaluation
        # (otherwise the result would be the same value): the same iterates as evaluating every node
        dirty = np.ones(n, dtype=np.bool_)
        for sweep in range(max_sweeps):
            change = 0.0
            for half in range(2):
                for ii in range(n_theta):
                    # v > 0: theta descending from the target; v < 0: ascending from it
                    i = (i_start - ii) % n_theta if half == 0 else (i_start + ii) % n_theta
                    for j in range(n_v):
                        if positive[j] != (half == 0):
                            continue
                        k = i * n_v + j
                        if not dirty[k]:
                            continue
                        dirty[k] = False
                        best = big
                        if in_target[k]:
                            best = 0.0
                        else:
                            for a in range(n_a):
                                r = a * n + k
                                k0 = base[r]
                                if k0 < 0:  # tumbling
                                    continue
                                k1 = k0 + n_v
                                if k1 >= n:  # theta wraps
                                    k1 -= n
                                p = fa[r]
                                q = fb[r]
                                # T_k = 1 + w_self T_k + sum_others w T, solved for T_k (a slow node's own
                                # cell); written out (a helper function or a tuple loop here runs 3x slower)
                                w_self = 0.0
                                rest = 0.0
                                w = (1.0 - p) * (1.0 - q)
                                if k0 == k:
                                    w_self += w
                                else:
                                    rest += w * steps[k0]
                                w = p * (1.0 - q)
                                if k1 == k:
                                    w_self += w
                                else:
                                    rest += w * steps[k1]
                                w = (1.0 - p) * q
                                if k0 + 1 == k:
                                    w_self += w
                                else:
                                    rest += w * steps[k0 + 1]
                                w = p * q
                                if k1 + 1 == k:
                                    w_self += w
                                else:
                                    rest += w * steps[k1 + 1]
                                if w_self >= 1.0 - 1e-6:
                                    continue
                                t = (1.0 + rest) / (1.0 - w_self)
                                if t < best:
                                    best = t
                        new = np.float32(min(best, big))
                        if new != steps[k]:
                            d = abs(np.float64(new) - np.float64(steps[k]))
                            if d > change:
                                change = d
                            steps[k] = new
                            for e in range(ptr[k], ptr[k + 1]):
                                dirty[pred[e]] = True
            if change < tol:
                return sweep + 1
        return max_sweeps

    _KERNEL.append(gauss_seidel)
    return gauss_seidel


def bang_bang_check(
    config: EnvConfig, target: float, n_fine: int = 13, n_theta: int = 360, n_v: int = 240, horizon: int = 600
) -> dict[str, Any]:
    """Compare the bang-bang action set with ``n_fine`` levels on [-alpha_max, alpha_max] (continuous alpha).

    Returns the mean and max over grid nodes reachable with both sets of
    ``T_bangbang - T_fine`` (periods) and the fraction of nodes where it exceeds 1 period.
    """
    fine = np.unique(
        np.concatenate([np.linspace(-config.alpha_max, config.alpha_max, n_fine), dp_alphas(config, target)])
    )
    out: dict[str, Any] = {"target": float(target), "n_fine": int(fine.size)}
    sols = {}
    for name, al in (
        ("bang_bang", dp_alphas(config, target)),
        ("pm_only", np.array([-config.alpha_max, config.alpha_max])),
        ("fine", fine),
    ):
        sols[name] = solve(config, target, n_theta, n_v, horizon, alphas=al, use_cache=False, fit_grid=False)
    ref = sols["fine"].steps
    for name in ("bang_bang", "pm_only"):
        t = sols[name].steps
        ok = (t < horizon - 1) & (ref < horizon - 1)
        diff = (t - ref)[ok]
        out[name] = {
            "mean_excess_periods": float(diff.mean()),
            "max_excess_periods": float(diff.max()),
            "frac_excess_over_1": float((diff > 1.0).mean()),
            "frac_unreachable_extra": float(((t >= horizon - 1) & (ref < horizon - 1)).mean()),
        }
    return out


class OptimalPolicy(Policy):
    """Minimum-time DP policy (one-step lookahead on the cached value function), then the feedback hold.

    Once captured (``d <= success_tolerance``) the energy-switching policy acts,
    which there is its :class:`~agents.policies.switching.HoldController` (and,
    for targets within 0.25 rad of 0 or pi, its pole logic: settle on the
    pole or hold on the target's side of it).

    Discrete levels whose one-step rate jump reaches the tolerance (e.g. ``success_tolerance`` 0.01 with
    the 7 default levels): the engaged hold is the lookahead :class:`~agents.policies.disk_hold.SequenceHold`,
    and targets the levels cannot hold within the tolerance are reported infeasible with the reason
    (:meth:`infeasible_reason`; ``min_time`` is ``None``).

    Memory (``state``, 2 columns per env): the hold's integrator bias and
    whether the hold is engaged (see :meth:`step`); pass it back with
    ``episode_start``. The per-target solutions are cached in memory (and on
    disk) keyed by the target, so a batch mixing targets solves each target
    once. Targets are rounded to 1e-9 rad for the key.
    """

    name = "optimal"
    #: memory per env: the hold's integrator bias (alpha units) and whether the hold is engaged (0/1)
    memory_size = 2
    #: solutions kept in memory (each ~1 MB on the default grid); beyond it the oldest is dropped
    #: (it stays in the disk cache). Above the 128 distinct targets a default evaluation batch can hold.
    max_solutions_in_memory = 256

    def __init__(self, config: EnvConfig, n_theta: int = 600, n_v: int = 400, horizon: int | None = None) -> None:
        super().__init__(config)
        self.horizon = horizon_for(config) if horizon is None else horizon
        self.n_theta, self.n_v = n_theta, n_v
        # refuse settings the DP cannot serve now, not at the first solve (target-independent sizes)
        grid_for(config, 0.0, n_theta, n_v)
        # the capture phase's hold logic of before issue 14's pole arc (its DP approach is the DP's own)
        self.capture = EnergySwitchingPolicy(config, pole_arc=False, arc_across="none")
        self._solutions: dict[float, DPSolution] = {}
        # discrete levels whose one-step rate jump reaches the tolerance: the lookahead hold (disk_hold)
        self.disk_hold = SequenceHold(config) if needs_sequence_hold(config) else None
        self._reasons: dict[float, str] = {}

    def initial_memory(self, n: int) -> np.ndarray:
        """Fresh memory rows: integrator bias 0, hold not engaged."""
        return np.zeros((n, self.memory_size))

    def solution(self, target: float) -> DPSolution:
        """The (cached) DP solution for ``target`` (rad)."""
        key = round(float(target) % TWO_PI, 9)
        sol = self._solutions.get(key)
        if sol is None:
            sol = solve(self.config, key, self.n_theta, self.n_v, self.horizon)
            self._solutions[key] = sol
            while len(self._solutions) > self.max_solutions_in_memory:
                self._solutions.pop(next(iter(self._solutions)))
        return sol

    def min_time(self, theta: float, theta_dot: float, target: float) -> float | None:
        """Minimum time (s) from (theta [rad], theta_dot [rad/s]) to ``d <= success_tolerance`` of ``target``.

        ``None`` where infeasible (the equilibria theta in {0, pi} with theta_dot = 0,
        tumbling rates, not reachable within the horizon, or a target that the levels cannot hold
        within the tolerance: :meth:`infeasible_reason`).
        """
        if self.infeasible_reason(target):
            return None
        return self.solution(target).min_time(float(theta), float(theta_dot), self.omega0)

    def infeasible_reason(self, target: float) -> str:
        """Why no policy can capture and hold ``target`` (rad) with these settings; empty where one can.

        Only for discrete levels whose one-step rate jump reaches the tolerance
        (:func:`agents.policies.disk_hold.needs_sequence_hold`): holding the tolerance disk needs the
        rate jump between the two levels bracketing alpha*, ``a + b`` (:func:`~agents.policies.disk_hold.rate_jump`),
        to fit in the disk's width ``2 success_tolerance``; otherwise every step end after the first leaves it.
        """
        if self.disk_hold is None:
            return ""
        key = round(float(target) % TWO_PI, 9)
        if key not in self._reasons:
            jump, tol = rate_jump(self.config, key), self.config.success_tolerance
            self._reasons[key] = (
                ""
                if jump <= 2.0 * tol
                else (
                    f"target {key:.6g} rad cannot be held within success_tolerance={tol:g} with the alpha levels "
                    f"{tuple(float(a) for a in self.config.alpha_levels)} at dt={self.config.dt:g} s: one control "
                    f"step of the two levels bracketing alpha* puts the normalized rate {jump:.4g} apart, more than "
                    f"the tolerance disk's width {2.0 * tol:g}"
                )
            )
            if self._reasons[key]:
                _LOG.warning("optimal policy: %s (reported infeasible)", self._reasons[key])
        return self._reasons[key]

    def _alpha(self, theta, theta_dot, target, obs, memory):
        alpha, memory[:, 0], memory[:, 1] = self.step(theta, theta_dot, target, memory[:, 0], memory[:, 1])
        return alpha, memory

    def dp_alpha(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The DP's one-step-lookahead alpha for states (rad, rad/s) and targets (rad); batched."""
        out = np.empty(theta.shape)
        keys = np.round(target % TWO_PI, 9)
        for key in np.unique(keys):
            m = keys == key
            sol = self.solution(float(key))
            out[m] = self.lookahead(theta[m], theta_dot[m], sol.alphas[None, :], sol.interpolate)
        return out

    def lookahead(
        self, theta: np.ndarray, theta_dot: np.ndarray, alphas: np.ndarray, to_go: Callable[..., np.ndarray]
    ) -> np.ndarray:
        """For states (theta [rad], theta_dot [rad/s], shape (N,)) the alpha among ``alphas`` (shape (1, A) or
        (N, A)) whose one-period successor ``(theta', v')`` (the nominal model, v in omega0) has the least time to go
        ``to_go(theta', v')`` (periods, shape (N, A)); successors past ``max_rate`` (tumbling) are never chosen."""
        th1, td1 = self.predict_next(theta[:, None], theta_dot[:, None], alphas)
        v1 = td1 / self.omega0
        q = np.where(np.abs(v1) > self.config.max_rate, np.inf, to_go(th1, v1))
        best = np.argmin(q, axis=1)
        return alphas[0, best] if alphas.shape[0] == 1 else alphas[np.arange(theta.size), best]

    def alpha(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Memoryless alpha (hold with bias 0 once captured) for states (rad, rad/s) and targets (rad); batched."""
        theta = np.atleast_1d(np.asarray(theta, dtype=np.float64))
        theta_dot = np.atleast_1d(np.asarray(theta_dot, dtype=np.float64))
        target = np.atleast_1d(np.asarray(target, dtype=np.float64))
        zeros = np.zeros(theta.shape)
        return self.step(theta, theta_dot, target, zeros, zeros)[0]

    def step(
        self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray, bias: np.ndarray, engaged: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(alpha, new integrator bias, new engaged flag 0/1) for one control period; batched.

        The hold engages on capture (``d <= success_tolerance``) and stays engaged while the
        state remains in the energy-switching policy's hold region (``d <= r_hold``: 0.3, less
        near the poles): a hold that converges from the tolerance's edge (an integrator's
        transient, an actuator-gain error) is not interrupted by bang-bang DP steps. Outside
        it, the DP's one-step lookahead acts and the bias is kept (frozen).
        """
        theta = np.atleast_1d(np.asarray(theta, dtype=np.float64))
        theta_dot = np.atleast_1d(np.asarray(theta_dot, dtype=np.float64))
        target = np.atleast_1d(np.asarray(target, dtype=np.float64))
        bias = np.atleast_1d(np.asarray(bias, dtype=np.float64))
        d = np.hypot(wrap_angle(theta - target), theta_dot / self.omega0)
        captured = d <= self.config.success_tolerance
        held, new_bias, in_region = self.capture.step(theta, theta_dot, target, bias, final_approach=False)
        hold = captured | ((np.asarray(engaged) > 0.5) & (in_region > 0.5))
        out = np.empty(theta.shape)
        if (~hold).any():
            out[~hold] = self.dp_alpha(theta[~hold], theta_dot[~hold], target[~hold])
        out[hold] = held[hold]
        if self.disk_hold is not None and hold.any():
            # the lookahead hold inside the disk (it re-centres where it cannot stay inside); outside the disk,
            # where no sequence of the two levels gets back in within its horizon, the DP steers back
            level, worst = self.disk_hold.plan(theta[hold], theta_dot[hold], target[hold])
            back = (worst > self.config.success_tolerance) & ~captured[hold]
            if back.any():
                rows = np.nonzero(hold)[0][back]
                level[back] = self.dp_alpha(theta[rows], theta_dot[rows], target[rows])
            out[hold] = level
        return out, np.where(hold, new_bias, bias), hold.astype(np.float64)


class TimeToGoTable:
    """The DP's minimum time to go (control periods) for any target, from a bank of solved targets.

    ``config``: the env configuration the DP models; ``n_targets`` (an integer in [4, 720]): the bank targets
    ``2 pi k / n_targets``, each solved by :func:`solve` (and cached on disk like every solution); ``n_theta``,
    ``n_v``: the DP grid. For a target between two bank targets the time to go is linear in the target between
    theirs. Every bank target must get the same uniform grid (the default tolerance and ``max_rate`` do), else
    ``ValueError``. With ``n_targets`` >= 2 pi / ``success_tolerance`` (128 at the default 0.05) every target lies
    within the tolerance of both bank targets next to it, so where both bank times are 0 the state is inside the
    target's own tolerance (the distance is convex).
    """

    def __init__(self, config: EnvConfig, n_targets: int = 128, n_theta: int = 600, n_v: int = 400) -> None:
        if isinstance(n_targets, bool) or not isinstance(n_targets, (int, np.integer)) or not 4 <= n_targets <= 720:
            raise ValueError(f"n_targets must be an integer in [4, 720], got {n_targets!r}")
        self.n_targets = int(n_targets)
        self.targets = TWO_PI * np.arange(self.n_targets) / self.n_targets
        solutions = [solve(config, float(t), n_theta, n_v) for t in self.targets]
        grids = {repr(s.grid.cache_spec()) for s in solutions}
        if len(grids) != 1 or not isinstance(solutions[0].grid, Grid):
            raise ValueError(
                "a target bank needs one uniform DP grid for every target; the env's success_tolerance "
                f"{config.success_tolerance:g} and max_rate {config.max_rate:g} refine it per target"
            )
        self.grid: Grid = solutions[0].grid
        self.horizon = solutions[0].horizon
        self.steps = np.stack([s.steps.reshape(-1) for s in solutions]).astype(np.float64)  # (K, nodes)

    def __call__(self, theta: np.ndarray, v: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Minimum periods to go from (theta [rad], v = theta_dot / omega0) to ``target`` [rad], arrays of one
        shape; values ``>= horizon - 1`` mean "not reachable within the horizon"."""
        idx, w = self.grid.stencil(np.asarray(theta, dtype=np.float64), np.asarray(v, dtype=np.float64))
        x = (np.asarray(target, dtype=np.float64) % TWO_PI) * (self.n_targets / TWO_PI)
        k0 = np.floor(x).astype(np.int64) % self.n_targets
        frac = x - np.floor(x)
        t0 = (self.steps[k0[..., None], idx] * w).sum(axis=-1)
        t1 = (self.steps[(k0[..., None] + 1) % self.n_targets, idx] * w).sum(axis=-1)
        return (1.0 - frac) * t0 + frac * t1


class BankOptimalPolicy(OptimalPolicy):
    """:class:`OptimalPolicy` for any target without a DP per target: its lookahead reads a :class:`TimeToGoTable`.

    The same one-step lookahead (:meth:`OptimalPolicy.lookahead`) and hold, on the bank's time to go for the
    episode's target, over ``{-alpha_max, alpha*(target), +alpha_max}`` (continuous; alpha* clipped to the bound)
    or the env's levels (discrete). For training data on many targets (:mod:`agents.imitation`): on the standard
    suite it holds 116 of the 119 starts (the per-target DP 117), its median capture 1.01x the DP time
    (agents/README.md, "Round 22"). ``min_time`` and the other per-target queries stay :class:`OptimalPolicy`'s.
    ``n_targets``: the bank (:class:`TimeToGoTable`).
    """

    def __init__(self, config: EnvConfig, n_targets: int = 128, n_theta: int = 600, n_v: int = 400) -> None:
        super().__init__(config, n_theta, n_v)
        self.table = TimeToGoTable(config, n_targets, n_theta, n_v)

    def dp_alpha(self, theta: np.ndarray, theta_dot: np.ndarray, target: np.ndarray) -> np.ndarray:
        """The bank's one-step-lookahead alpha for states (rad, rad/s) and targets (rad); batched."""
        target = np.asarray(target, dtype=np.float64)
        if self.config.action_type == "discrete":
            alphas = np.asarray(self.config.alpha_levels, dtype=np.float64)[None, :]
        else:
            am = self.config.alpha_max
            a_star = np.clip(equilibrium_alpha(target), -am, am)
            alphas = np.stack([np.full(target.shape, -am), a_star, np.full(target.shape, am)], axis=1)
        return self.lookahead(theta, theta_dot, alphas, lambda th, v: self.table(th, v, target[:, None]))
