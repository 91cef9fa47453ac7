"""The integral hold under an unknown actuator gain / R scale, and its anti-windup at the alpha bounds (issue 14)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from agents.policies import HoldController, make_policy
from lorentz_gym.physics import wrap_angle
from lorentz_gym.task import decode_observation

PAPER_TARGET = 5.0 * math.pi / 3.0
#: targets (rad): saddles with |sin| from 0.48 to 1 on both sides, and one near pi (pole logic, |sin| < 0.25)
TARGETS = (PAPER_TARGET, 0.5, 2.0, 2.64, math.pi / 2, math.pi - 0.2)


@pytest.fixture(autouse=True, scope="module")
def _tmp_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("LORENTZ_GYM_CACHE", str(tmp_path_factory.mktemp("lorentz_cache")))
    yield
    mp.undo()


class _PDHold(HoldController):
    """The hold without integral action (p = 0 pole placement): the PD law the policies had before issue 14."""

    def __init__(self, config):
        super().__init__(config, p=0.0)


class _NaiveIntegralHold(HoldController):
    """The same PID law without anti-windup: integrates whatever the saturation does."""

    def step(self, theta, theta_dot, target, bias):
        _, _, ki = self.gains(target)
        b = bias + ki * wrap_angle(theta - target) * self.dtau
        return np.clip(self.pd_command(theta, theta_dot, target) + b, self.alpha_min, self.alpha_max), b


def _run_policy(policy, env, theta, rate, target, steps):
    """Distances d after each step of one episode, the policy's state passed back (SB3 convention)."""
    omega0 = env.unwrapped.config.omega0
    obs, _ = env.reset(options={"theta": theta, "theta_dot": rate * omega0, "target": target})
    state, start, dist = None, [True], []
    for _ in range(steps):
        action, state = policy.predict(obs, state=state, episode_start=start)
        start = [False]
        obs, _, terminated, _, info = env.step(action)
        dist.append(info["distance"])
        assert not terminated
    return np.array(dist)


@pytest.mark.parametrize("plant", [{"alpha_gain": 0.8}, {"alpha_gain": 1.2}, {"R_scale": 0.9, "alpha_gain": 1.1}])
@pytest.mark.parametrize("name", ["energy-switching", "optimal"])
def test_integral_hold_converges_under_unknown_gain(name, plant):
    """From a captured state the hold converges onto the target; the PD hold settles outside the tolerance."""
    env = gym.make("LorentzPendulum-v0", **plant)
    tol = env.unwrapped.config.success_tolerance
    policy = make_policy(name, env, **({"n_theta": 120, "n_v": 80} if name == "optimal" else {}))
    for target in TARGETS:
        for x0, v0 in ((0.04, 0.0), (-0.03, 0.02)):  # captured: d <= 0.05
            d = _run_policy(policy, env, target + x0, v0, target, 200)
            assert d.max() <= 0.3, (target, x0, v0, d.max())  # never leaves the hold region (no DP re-entry)
            assert np.all(d[-50:] <= tol), (target, x0, d[-50:].max())
            if abs(math.sin(target)) >= 0.25:  # saddle targets: converged, not merely inside the tolerance
                assert d[-1] < 0.01, (target, x0, d[-1])
    if name == "energy-switching" and plant.get("alpha_gain") in (0.8, 1.2):
        # the same scenario with the PD hold (no integrator) settles outside the tolerance
        from agents.policies import EnergySwitchingPolicy

        pd_policy = EnergySwitchingPolicy(env.unwrapped.config, hold=_PDHold(env.unwrapped.config))
        d = _run_policy(pd_policy, env, PAPER_TARGET + 0.04, 0.0, PAPER_TARGET, 200)
        assert d[-1] > tol


def test_hold_bias_estimates_the_gain_error():
    """At rest the integrator bias is alpha* (1/g - 1): it cancels the actuator-gain error."""
    env = gym.make("LorentzPendulum-v0", alpha_gain=0.8)
    policy = make_policy("energy-switching", env)
    omega0 = env.unwrapped.config.omega0
    target = 0.5
    obs, _ = env.reset(options={"theta": target + 0.03, "theta_dot": 0.0, "target": target})
    state, start = None, [True]
    for _ in range(250):
        action, state = policy.predict(obs, state=state, episode_start=start)
        start = [False]
        obs, *_ = env.step(action)
    a_star = -2.0 * math.cos(target)
    assert state[0, 0] == pytest.approx(a_star * (1 / 0.8 - 1), rel=0.02)
    th, td, _ = decode_observation(obs, omega0)
    assert abs(wrap_angle(th - target)) < 1e-3


def _hold_trace(hold_cls, target, x0, v0, gain, steps=200):
    """Run a bare hold controller on the env: per step (PD part, command, bias after the call)."""
    env = gym.make("LorentzPendulum-v0", alpha_gain=gain)
    cfg = env.unwrapped.config
    hold = hold_cls(cfg)
    obs, _ = env.reset(options={"theta": target + x0, "theta_dot": v0 * cfg.omega0, "target": target})
    bias, rows = np.zeros(1), []
    for _ in range(steps):
        th, td, tg = decode_observation(obs[None], cfg.omega0)
        pd = hold.pd_command(th, td, tg)
        alpha, bias = hold.step(th, td, tg, bias)
        obs, _, terminated, _, info = env.step(np.asarray(alpha / cfg.alpha_max, np.float32))
        rows.append((pd[0], alpha[0], bias[0], info["distance"]))
        if terminated:
            break
    return np.array(rows), hold


def _integrator_held_steps(rows, lo, hi):
    """Longest run of steps with the command on a bound while the PD part alone lies inside the bounds."""
    pd, alpha = rows[:, 0], rows[:, 1]
    held = ((alpha >= hi) | (alpha <= lo)) & (pd > lo) & (pd < hi)
    best = run = 0
    for h in held:
        run = run + 1 if h else 0
        best = max(best, run)
    return best


@pytest.mark.parametrize(("target", "x0", "v0"), [(0.5, -0.2, -0.15), (0.5, -0.2, 0.0), (2.64, 0.2, 0.15)])
def test_anti_windup(target, x0, v0):
    """Saturating recoveries under gain 0.8: the integrator never keeps the command on a bound > 1 step."""
    rows, hold = _hold_trace(HoldController, target, x0, v0, 0.8)
    lo, hi = hold.alpha_min, hold.alpha_max
    a_star = -2.0 * math.cos(target)
    assert np.sum((rows[:, 1] >= hi) | (rows[:, 1] <= lo)) >= 10  # the scenario does saturate
    assert _integrator_held_steps(rows, lo, hi) <= 1
    pd, b = rows[:, 0], rows[:, 2]
    assert np.all((pd + b <= hi + 1e-12) | (b <= 0.0)) and np.all((pd + b >= lo - 1e-12) | (b >= 0.0))
    assert np.all((b >= lo - a_star - 1e-12) & (b <= hi - a_star + 1e-12))
    assert rows[-1, 3] < 0.01  # and it converges
    # the naive integrator winds up: the command stays on the bound for many steps after the PD part left it
    naive, _ = _hold_trace(_NaiveIntegralHold, target, x0, v0, 0.8)
    assert _integrator_held_steps(naive, lo, hi) > 5


def test_integrator_bounded_when_the_hold_is_lost():
    """From outside the hold's basin the state escapes with the command saturated; the bias stays in range."""
    rows, hold = _hold_trace(HoldController, 0.5, -0.2, -0.2, 0.8)
    assert rows[-1, 3] > 0.3  # escaped (the capture law would take over in the policy)
    a_star = -2.0 * math.cos(0.5)
    assert np.all((rows[:, 2] >= hold.alpha_min - a_star - 1e-12) & (rows[:, 2] <= hold.alpha_max - a_star + 1e-12))
    naive, _ = _hold_trace(_NaiveIntegralHold, 0.5, -0.2, -0.2, 0.8)
    assert np.abs(naive[-1, 2]) > 5.0


@pytest.mark.parametrize("name", ["energy-switching", "optimal"])
def test_memory_rows_are_independent(name):
    """Batched predict keeps one integrator per row; episode_start resets only its rows."""
    env = gym.make("LorentzPendulum-v0", alpha_gain=0.8)
    cfg = env.unwrapped.config
    policy = make_policy(name, env, **({"n_theta": 120, "n_v": 80} if name == "optimal" else {}))
    from lorentz_gym.task import observation_components

    tg = np.array([0.5, 2.0, PAPER_TARGET])
    th = tg + np.array([0.03, -0.02, 0.01])
    obs = np.stack(observation_components(th, 0.0 * th, tg, cfg.R, cfg.omega0, cfg.max_rate), axis=1)
    obs = obs.astype(np.float32)
    state = None
    for _ in range(5):
        batch, state = policy.predict(obs, state=state, episode_start=np.zeros(3, bool))
    rows_state = [None] * 3
    for _ in range(5):
        rows = []
        for j in range(3):
            a, rows_state[j] = policy.predict(obs[j], state=rows_state[j], episode_start=[False])
            rows.append(a)
    np.testing.assert_array_equal(batch, np.array(rows))
    np.testing.assert_array_equal(state, np.concatenate(rows_state))
    _, reset = policy.predict(obs, state=state, episode_start=np.array([False, True, False]))
    np.testing.assert_array_equal(reset[1], policy.predict(obs[1])[1][0])  # row 1 restarts: one step's bias
    assert abs(reset[0, 0]) > abs(state[0, 0])  # rows 0 and 2 keep integrating
    assert abs(reset[2, 0]) > abs(state[2, 0])


def _robustness_module():
    from _benchmark_scripts import load_benchmark

    return load_benchmark("robustness")


def test_robustness_sweep_writes_tables_figure_and_json(tmp_path):
    """A small sweep (2 scenarios, the gain and dt axes, energy-switching): every point, both action types."""
    import json

    pytest.importorskip("matplotlib")
    mod = _robustness_module()
    scen = tmp_path / "two.json"
    scen.write_text(
        json.dumps(
            {
                "scenarios": [
                    {"name": "paper", "theta": math.pi, "theta_dot": 0.0015, "target": 5.0 * math.pi / 3.0},
                    {"name": "rot", "theta": 3.93, "theta_dot": 1.59 * 1.3478e-3, "target": 4.874},
                ]
            }
        )
    )
    out = tmp_path / "out"
    rc = mod.main(
        ["--scenarios", str(scen), "--axes", "gain", "dt", "--policies", "energy-switching", "--out-dir", str(out)]
    )
    assert rc == 0
    res = json.loads((out / "robustness.json").read_text())
    assert (out / "robustness.png").stat().st_size > 1000
    md = (out / "robustness.md").read_text()
    assert "Success (%) vs actuator gain" in md and "Success (%) vs control period" in md
    for at in ("continuous", "discrete"):
        runs = res["runs"][f"energy-switching/{at}"]
        assert [p["value"] for p in runs["gain"]] == [0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3]
        assert [p["value"] for p in runs["dt"]] == [15.0, 30.0, 60.0, 120.0]
        assert all(p["episodes"] == 2 for p in runs["gain"] + runs["dt"])
        nominal = next(p for p in runs["gain"] if p["value"] == 1.0)
        assert nominal["success_rate"] == 1.0 and nominal["env_kwargs"] == {"action_type": at}
        assert nominal["median_capture_over_optimal"] is not None  # the nominal runs get the DP yardstick
        assert next(p for p in runs["gain"] if p["value"] == 0.7)["env_kwargs"]["alpha_gain"] == 0.7
    assert set(res["dp_accuracy"]) == set()  # the optimal policy was not run


def test_robustness_axis_probe_names_a_missing_env_option():
    mod = _robustness_module()
    assert mod.axis_available("alpha_gain", 1.0) is None
    why = mod.axis_available("no_such_option", 0.0)
    assert why is not None and "no_such_option" in why
