"""The minimum-time DP policy: value function, infeasible states, cache, bang-bang, and versus energy switching."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from agents.policies import make_policy
from agents.policies.optimal import bang_bang_check, cache_dir, solve
from lorentz_gym.config import EnvConfig

GRID = {"n_theta": 360, "n_v": 240}  # small for test time; the default grid is 600 x 400
PAPER_TARGET = 5.0 * math.pi / 3.0


@pytest.fixture(autouse=True, scope="module")
def _tmp_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("LORENTZ_GYM_CACHE", str(tmp_path_factory.mktemp("lorentz_cache")))
    yield
    mp.undo()


def first_entry(policy, env, theta, theta_dot, target, steps=400):
    """(first step with d <= tol or None, held from some step to the end)."""
    obs, _ = env.reset(options={"theta": theta, "theta_dot": theta_dot, "target": target})
    tol = env.unwrapped.config.success_tolerance
    first, last_out = None, 0
    state, start = None, [True]
    for k in range(1, steps + 1):
        action, state = policy.predict(obs, state=state, episode_start=start)
        start = [False]
        obs, _, terminated, _, info = env.step(action)
        if terminated:
            return first, False
        if info["distance"] <= tol:
            first = k if first is None else first
        else:
            last_out = k
    return first, last_out < steps


def test_min_time_values():
    cfg = EnvConfig.from_kwargs(action_type="discrete")
    policy = make_policy("optimal", cfg, **GRID)
    # the uncontrollable equilibria: every alpha leaves them in place
    assert policy.min_time(0.0, 0.0, PAPER_TARGET) is None
    assert policy.min_time(math.pi, 0.0, PAPER_TARGET) is None
    assert policy.min_time(1.0, 7.0 * cfg.omega0, PAPER_TARGET) is None  # beyond the tumbling limit
    t = policy.min_time(math.pi, 0.0015, PAPER_TARGET)
    assert t is not None and 20 * cfg.dt < t < 100 * cfg.dt
    assert policy.min_time(PAPER_TARGET, 0.0, PAPER_TARGET) == 0.0
    # near (not at) the equilibria the time is finite
    assert policy.min_time(0.02, 0.0, PAPER_TARGET) is not None


def test_cache_roundtrip():
    cfg = EnvConfig.from_kwargs()
    a = solve(cfg, 2.0, n_theta=120, n_v=80)
    files = list(cache_dir().glob("*.npz"))
    assert files, "solution not cached"
    b = solve(cfg, 2.0, n_theta=120, n_v=80)
    np.testing.assert_array_equal(a.steps, b.steps)
    c = solve(cfg, 2.0, n_theta=120, n_v=80, use_cache=False)
    np.testing.assert_allclose(a.steps, c.steps, atol=1e-4)
    other = solve(EnvConfig.from_kwargs(dt=20.0), 2.0, n_theta=120, n_v=80)
    assert not np.array_equal(other.steps, a.steps)  # the key depends on dt
    with pytest.raises(ValueError, match="n_theta"):
        solve(cfg, 2.0, n_theta=2)


def test_bang_bang_is_as_good_as_fine_levels():
    out = bang_bang_check(EnvConfig.from_kwargs(), PAPER_TARGET, n_fine=9, n_theta=180, n_v=120)
    assert out["bang_bang"]["mean_excess_periods"] < 0.5
    assert out["bang_bang"]["frac_unreachable_extra"] == 0.0


@pytest.mark.parametrize("action_type", ["continuous", "discrete"])
def test_optimal_beats_energy_switching(action_type):
    env = gym.make("LorentzPendulum-v0", action_type=action_type)
    cfg = env.unwrapped.config
    opt = make_policy("optimal", env, **GRID)
    heuristic = make_policy("energy-switching", env)
    # two targets (one DP solve each, shared with the other tests through the cache)
    scenarios = [
        (math.pi, 0.0015, PAPER_TARGET),
        (4.0, -0.8 * cfg.omega0, PAPER_TARGET),
        (0.3, 1.5 * cfg.omega0, 2.0),
    ]
    both = 0
    for theta, theta_dot, target in scenarios:
        t_opt, held_opt = first_entry(opt, env, theta, theta_dot, target)
        t_es, held_es = first_entry(heuristic, env, theta, theta_dot, target)
        assert t_opt is not None and held_opt, (theta, theta_dot, target)
        # the value function predicts the capture time (grid tolerance: 2 periods)
        assert abs(t_opt - opt.min_time(theta, theta_dot, target) / cfg.dt) <= 2.0
        if t_es is not None and held_es:
            both += 1
            assert t_opt <= t_es + 2, (theta, theta_dot, target, t_opt, t_es)
    assert both >= 2


def test_batch_equals_rows_optimal():
    env = gym.make("LorentzPendulum-v0", action_type="discrete")
    cfg = env.unwrapped.config
    policy = make_policy("optimal", env, **GRID)
    from lorentz_gym.task import observation_components

    rng = np.random.default_rng(3)
    th = rng.uniform(0, 2 * np.pi, 20)
    v = rng.uniform(-2, 2, 20) * cfg.omega0
    tg = np.where(np.arange(20) % 2 == 0, PAPER_TARGET, 2.0)
    th[0], v[0] = PAPER_TARGET + 0.01, 0.0  # captured: the hold controller acts
    obs = np.stack(observation_components(th, v, tg, cfg.R, cfg.omega0, cfg.max_rate), axis=1).astype(np.float32)
    batch, state = policy.predict(obs)
    assert state.shape == (20, 2) and state[0, 1] == 1.0  # row 0: the hold engaged
    rows = [policy.predict(o) for o in obs]
    np.testing.assert_array_equal(batch, [a for a, _ in rows])
    np.testing.assert_array_equal(state, np.concatenate([s for _, s in rows]))


def test_default_grid_is_uniform_and_unchanged():
    from agents.policies.optimal import Grid, grid_for

    assert grid_for(EnvConfig.from_kwargs(), PAPER_TARGET) == Grid(600, 400, 6.0)


def test_grid_follows_tolerance_and_max_rate():
    """Small tolerance: the target disk holds nodes; large max_rate: the v grid reaches it with growing cells."""
    from agents.policies.optimal import RATE_CELLS_PER_TOL, THETA_CELLS_PER_TOL, TensorGrid, grid_for

    cfg = EnvConfig.from_kwargs(success_tolerance=0.01)
    grid = grid_for(cfg, PAPER_TARGET, 180, 120)
    assert isinstance(grid, TensorGrid)
    th, v = grid.nodes()
    in_disk = np.hypot(np.abs((th - PAPER_TARGET + np.pi) % (2 * np.pi) - np.pi), v) <= 0.01
    assert in_disk.sum() >= 4
    near = np.abs(grid.theta_nodes - PAPER_TARGET) < 0.03
    assert np.diff(grid.theta_nodes[near]).max() <= 0.01 / THETA_CELLS_PER_TOL + 1e-12
    assert np.diff(grid.v_nodes[np.abs(grid.v_nodes) < 0.03]).max() <= 0.01 / RATE_CELLS_PER_TOL + 1e-12
    assert np.all(np.diff(grid.theta_nodes) > 0) and np.all(np.diff(grid.v_nodes) > 0)
    fast = grid_for(EnvConfig.from_kwargs(max_rate=40.0), PAPER_TARGET, 180, 120)
    assert fast.v_nodes[-1] == pytest.approx(40.0) and fast.v_nodes[0] == pytest.approx(-40.0)
    assert fast.n_v < 300  # geometric growth beyond 6 omega0, not 40/0.05 uniform cells
    # interpolation on the tensor grid reproduces a bilinear function exactly
    rng = np.random.default_rng(0)
    pt = rng.uniform(0.5, 5.5, 200), rng.uniform(-30, 30, 200)
    thf, vf = fast.nodes()
    idx, w = fast.stencil(*pt)
    np.testing.assert_allclose(((2.0 * thf + 0.5 * vf).reshape(-1)[idx] * w).sum(-1), 2.0 * pt[0] + 0.5 * pt[1])


@pytest.mark.parametrize("env_kwargs", [{"success_tolerance": 0.01}, {"max_rate": 40.0}])
def test_optimal_serves_non_default_settings(env_kwargs):
    """Was: every start 'infeasible' (tol 0.01) or 0 of 6 captured (max_rate 40) on the fixed grid."""
    env = gym.make("LorentzPendulum-v0", **env_kwargs)
    cfg = env.unwrapped.config
    policy = make_policy("optimal", env, **GRID)
    for theta, rate in ((math.pi, 1.1), (4.0, -0.8)):
        t = policy.min_time(theta, rate * cfg.omega0, PAPER_TARGET)
        assert t is not None
        first, held = first_entry(policy, env, theta, rate * cfg.omega0, PAPER_TARGET)
        assert first is not None and held, (env_kwargs, theta, rate)
        assert abs(first - t / cfg.dt) <= max(3.0, 0.1 * t / cfg.dt), (first, t / cfg.dt)  # coarse 360 x 240 base


def test_optimal_refuses_settings_it_cannot_serve():
    with pytest.raises(ValueError, match="dt=0.5"):
        make_policy("optimal", EnvConfig.from_kwargs(dt=0.5), **GRID)
    with pytest.raises(ValueError, match="success_tolerance=0.001"):
        make_policy("optimal", EnvConfig.from_kwargs(success_tolerance=0.001), n_theta=20000, n_v=400)
    many = tuple(np.linspace(-3.0, 3.0, 61))  # the default 600 x 400 grid x 61 levels: 14.6 M transitions
    with pytest.raises(ValueError, match="61 alpha levels.*fewer alpha_levels"):
        make_policy("optimal", EnvConfig.from_kwargs(action_type="discrete", alpha_levels=many))


@pytest.mark.parametrize(
    ("action_type", "fit_grid", "env_kwargs"),
    [
        ("continuous", True, {}),  # a tensor grid (the 150 x 100 base refined about the target)
        ("discrete", True, {}),
        ("continuous", False, {}),  # the uniform grid (its own compiled stencil, the default grid's kind)
        ("discrete", False, {"dt": 60.0}),
        ("continuous", True, {"max_rate": 12.0}),  # geometric rate cells beyond 6 omega0
    ],
)
def test_numba_solver_agrees_with_numpy(action_type, fit_grid, env_kwargs):
    """The compiled Gauss-Seidel solve reaches the reference Jacobi iteration's fixed point."""
    pytest.importorskip("numba")
    cfg = EnvConfig.from_kwargs(action_type=action_type, **env_kwargs)
    # the uniform grid needs cells fine enough for nodes in the 0.05 target disk
    n_theta, n_v = (150, 100) if fit_grid else (300, 200)
    kw = {"n_theta": n_theta, "n_v": n_v, "use_cache": False, "fit_grid": fit_grid}
    ref = solve(cfg, PAPER_TARGET, solver="numpy", **kw)
    fast = solve(cfg, PAPER_TARGET, solver="numba", **kw)
    assert type(ref.grid).__name__ == ("TensorGrid" if fit_grid else "Grid")
    reach_ref, reach_fast = ref.steps < ref.horizon - 1, fast.steps < fast.horizon - 1
    np.testing.assert_array_equal(reach_ref, reach_fast)
    diff = np.abs(ref.steps - fast.steps)[reach_ref]
    assert diff.max() < 0.1 and diff.mean() < 1e-3  # periods; the 1e-3 stopping rule of the Jacobi iteration
    assert fast.iterations < ref.iterations / 3
    with pytest.raises(ValueError, match="solver"):
        solve(cfg, PAPER_TARGET, n_theta=150, n_v=100, solver="fortran")
