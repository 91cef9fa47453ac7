"""The scenario runner: success definition, exact and deterministic rollouts, backends, JSON schema."""

from __future__ import annotations

import json
import math

import gymnasium as gym
import numpy as np
import pytest

import lorentz_gym  # noqa: F401
from agents.evaluate import capture_step, episode_from_trajectory, evaluate, run_episodes, summarize
from agents.scenarios import Scenario, load_scenarios, save_scenarios
from lorentz_gym.config import EnvConfig
from lorentz_gym.physics import distance, rk4_step

TOL = 0.05


class ConstantPolicy:
    """Always the same action: continuous a in [-1, 1] or a discrete index (SB3 predict convention)."""

    def __init__(self, action: float | int, discrete: bool = False) -> None:
        self.action, self.discrete = action, discrete

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if self.discrete:
            return (np.int64(self.action) if obs.ndim == 1 else np.full(obs.shape[0], self.action)), state
        if obs.ndim == 1:
            return np.array([self.action], dtype=np.float32), state
        return np.full((obs.shape[0], 1), self.action, dtype=np.float32), state


class BangPolicy:
    """A closed-loop feedback law on the observation (alpha_max * sign of a state function), batch-safe."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float64)
        o = obs.reshape(-1, obs.shape[-1])
        a = np.where(o[:, 2] * o[:, 5] + 0.3 * o[:, 7] > 0, 1.0, -0.4).astype(np.float32)[:, None]
        return (a[0] if obs.ndim == 1 else a), state


class CountingStatePolicy:
    """Uses SB3's recurrent state: counts steps since episode_start, switches alpha after 10 steps."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        n = 1 if obs.ndim == 1 else obs.shape[0]
        start = np.asarray(episode_start, dtype=bool).reshape(n)
        count = np.zeros(n, dtype=np.int64) if state is None else np.asarray(state).reshape(n).copy()
        count[start] = 0
        a = np.where(count < 10, 1.0, -1.0 / 3.0).astype(np.float32)[:, None]
        count += 1
        return (a[0] if obs.ndim == 1 else a), count


# -- the success definition on crafted trajectories ----------------------------------------------
def _score(d, terminated=False, alphas=None):
    d = np.asarray(d, dtype=float)
    t = 30.0 * np.arange(d.size)
    a = np.zeros(d.size - 1) if alphas is None else np.asarray(alphas, dtype=float)
    return episode_from_trajectory("x", t, d, a, 2 * a, np.ones(d.size - 1), terminated, TOL)


@pytest.mark.parametrize(
    ("d", "capture"),
    [
        ([0.01, 0.02, 0.0], 0),  # inside throughout, including the reset state
        ([1.0, 0.5, 0.04, 0.03, 0.05], 2),  # enters at step 2 and stays; d == tol counts as inside
        ([1.0, 0.01, 0.01, 0.2], None),  # captured then lost: not a capture
        ([1.0, 0.01, 0.2, 0.04, 0.01], 3),  # lost and captured again: the last entry counts
        ([1.0, 0.5, 0.3, 0.06], None),  # never inside
        ([1.0, 0.5, 0.3, 0.01], 3),  # inside only on the last step: captured there
        ([1.0, 0.01, float("nan"), 0.01], 3),  # NaN is outside
    ],
)
def test_capture_step_and_success(d, capture):
    assert capture_step(d, TOL) == capture
    ep = _score(d)
    assert ep.success is (capture is not None)
    assert ep.capture_time_s == (None if capture is None else 30.0 * capture)
    assert ep.final_distance == pytest.approx(d[-1], nan_ok=True)


@pytest.mark.parametrize(
    ("d", "first"),
    [
        ([0.01, 0.2, 0.0], 0),  # the reset state counts
        ([1.0, 0.01, 0.2, 0.04, 0.01], 1),  # first entry 1, capture 3 (the case above)
        ([1.0, 0.5, 0.05], 2),  # d == tol counts as inside, as for capture_step
        ([1.0, float("nan"), 0.06], None),  # never inside; NaN is outside
    ],
)
def test_first_entry_step(d, first):
    from agents.scoring import first_entry_step

    assert first_entry_step(d, TOL) == first
    capture = capture_step(d, TOL)
    assert capture is None or (first is not None and first <= capture)


def test_terminated_is_not_success_and_metrics():
    ep = _score([1.0, 0.01, 0.01], terminated=True)
    assert not ep.success and ep.terminated and ep.capture_time_s == 30.0
    ep = _score([1.0, 0.5, 0.3, 0.2, 0.1, 0.01], alphas=[3, 3, -1, -1, 3])
    assert ep.switches == 2 and ep.steps == 5
    assert ep.mean_abs_alpha == pytest.approx(11 / 5) and ep.mean_abs_q_over_m == pytest.approx(22 / 5)
    assert ep.return_ == 5.0
    with pytest.raises(ValueError, match="length"):
        episode_from_trajectory("x", [0, 1], [1, 1], [0, 0], [0, 0], [0, 0], False, TOL)
    with pytest.raises(ValueError, match="at least one"):
        capture_step([], TOL)


def test_summary_statistics():
    eps = [_score([1, 0.5, 0.01, 0.01]), _score([1, 0.01, 0.01, 0.01]), _score([1, 1, 1, 1])]
    eps[0].optimal_time_s, eps[1].optimal_time_s, eps[2].optimal_time_s = 30.0, 30.0, None
    s = summarize(eps, orbital_period_s=60.0, wall_time_s=1.5)
    assert s["success_rate"] == pytest.approx(2 / 3) and s["successes"] == 2 and s["episodes"] == 3
    assert s["median_capture_time_s"] == 45.0 and s["p90_capture_time_s"] == pytest.approx(57.0)
    assert s["median_capture_time_orbits"] == 0.75
    assert s["median_capture_over_optimal"] == pytest.approx(1.5)  # ratios 2 and 1
    assert s["feasible_episodes"] == 2 and s["success_rate_feasible"] == 1.0
    assert s["wall_time_s"] == 1.5


# -- rollouts: exact, deterministic, identical across backends --------------------------------------
SCEN = [
    Scenario("at-target", math.pi / 2, 0.0, math.pi / 2),  # equilibrium of alpha* = 0: held from step 0
    Scenario("leaves-target", math.pi / 2 + 0.03, 0.0, math.pi / 2),  # inside at first, then drifts off: lost
    Scenario("paper", math.pi, 0.0015, 5 * math.pi / 3),
    Scenario("fast", 1.0, 0.006, 2.0),  # 4.4 omega0 with alpha = 0: keeps rotating
]


def _scenario_file(tmp_path):
    return save_scenarios(tmp_path / "small.json", SCEN)


def test_rollout_matches_an_independent_integration(tmp_path):
    scs = load_scenarios(_scenario_file(tmp_path))
    eps = run_episodes(ConstantPolicy(0.0), scs, max_episode_steps=120)
    cfg = EnvConfig.from_kwargs()
    for s, ep in zip(scs, eps, strict=True):
        th, thd = s.theta, s.theta_dot
        d = [distance(th, thd, s.target, cfg.omega0)]
        for _ in range(120):
            th, thd = rk4_step(th, thd, 0.0, cfg.R, cfg.dt, cfg.substeps)
            d.append(distance(th, thd, s.target, cfg.omega0))
        assert ep.steps == 120 and ep.final_distance == pytest.approx(d[-1], rel=1e-9, abs=1e-12)
        c = next((k for k in range(len(d)) if all(x <= TOL for x in d[k:])), None)
        assert ep.success is (c is not None) and ep.capture_time_s == (None if c is None else c * cfg.dt)
        assert ep.mean_abs_alpha == 0.0 and ep.switches == 0
    assert [e.success for e in eps] == [True, False, False, False]
    assert eps[0].capture_time_s == 0.0
    assert eps[1].trajectory is None


def test_single_batch_and_vector_backends_agree():
    scs = SCEN + [Scenario(f"s{i}", 0.7 * i, (-1) ** i * 0.0004 * i, 0.9 * i + 0.2) for i in range(6)]
    for policy, kw in (
        (BangPolicy(), {}),
        (CountingStatePolicy(), {"obs_noise": 0.02}),
        (ConstantPolicy(5, discrete=True), {"action_type": "discrete"}),
    ):
        ref = run_episodes(policy, scs, kw, rollout="single", max_episode_steps=150)
        for backend, bs in (("batch", 128), ("batch", 3)):
            got = run_episodes(policy, scs, kw, rollout=backend, batch_size=bs, max_episode_steps=150)
            assert [e.to_json() for e in got] == [e.to_json() for e in ref], (backend, bs, kw)
    # a terminated episode (tumbling) ends early
    eps = run_episodes(ConstantPolicy(1.0), [Scenario("tumble", math.pi, 0.0079, 1.0)], max_episode_steps=150)
    assert eps[0].terminated and not eps[0].success and eps[0].steps < 150


def test_state_is_threaded_and_reset_per_episode():
    scs = [Scenario("a", 1.0, 0.0, 2.0), Scenario("b", 2.0, 0.0, 3.0)]
    for backend in ("single", "batch"):
        eps = run_episodes(CountingStatePolicy(), scs, rollout=backend, max_episode_steps=30, keep_trajectories=True)
        for ep in eps:
            a = ep.trajectory["alpha"][1:]
            assert np.all(a[:10] == pytest.approx(3.0)) and np.all(a[10:] == pytest.approx(-1.0))
            assert ep.switches == 1


def test_evaluate_is_deterministic_and_json_schema(tmp_path):
    scs = load_scenarios(_scenario_file(tmp_path))
    kw = {"action_type": "continuous", "obs_noise": 0.01}
    doc1, _ = evaluate(BangPolicy(), scs, kw, policy_name="bang", optimal=[10.0, None, 3000.0, None])
    doc2, _ = evaluate(BangPolicy(), scs, kw, policy_name="bang", optimal=[10.0, None, 3000.0, None])
    assert doc1["episodes"] == doc2["episodes"]
    doc = json.loads(json.dumps(doc1, allow_nan=False))
    assert {"policy", "action_type", "env_kwargs", "summary", "episodes"} <= set(doc)
    assert doc["policy"] == "bang" and doc["action_type"] == "continuous" and doc["env_kwargs"] == kw
    s = doc["summary"]
    for key in (
        "success_rate",
        "median_capture_time_s",
        "p90_capture_time_s",
        "median_capture_time_orbits",
        "p90_capture_time_orbits",
        "median_capture_over_optimal",
        "mean_abs_alpha",
        "episodes",
        "wall_time_s",
    ):
        assert key in s
    assert s["episodes"] == 4
    assert [e["name"] for e in doc["episodes"]] == [sc.name for sc in scs]
    types = {
        "name": str,
        "success": bool,
        "capture_time_s": (float, type(None)),
        "optimal_time_s": (float, type(None)),
        "final_distance": float,
        "mean_abs_alpha": float,
        "mean_abs_q_over_m": float,
        "switches": int,
        "return": float,
    }
    for e in doc["episodes"]:
        for key, t in types.items():
            assert isinstance(e[key], t), (key, e[key])
        assert (e["capture_time_s"] is None) or e["capture_time_s"] >= 0
    assert [e["optimal_time_s"] for e in doc["episodes"]] == [10.0, None, 3000.0, None]
    # mean |q/m| is |alpha| converted with eq. (19)
    cfg = EnvConfig.from_kwargs()
    per = abs(cfg.params.alpha_to_q_over_m(1.0))
    for e in doc["episodes"]:
        assert e["mean_abs_q_over_m"] == pytest.approx(e["mean_abs_alpha"] * per, rel=1e-12)
    with pytest.raises(ValueError, match="one time per scenario"):
        evaluate(BangPolicy(), scs, kw, optimal=[1.0])


def test_runner_input_validation():
    with pytest.raises(ValueError, match="backend"), pytest.warns(DeprecationWarning, match="rollout="):
        run_episodes(ConstantPolicy(0.0), SCEN, backend="gpu")
    with pytest.raises(ValueError, match="batch_size"):
        run_episodes(ConstantPolicy(0.0), SCEN, batch_size=0)
    with pytest.raises(ValueError, match="max_rate"):
        run_episodes(ConstantPolicy(0.0), SCEN, {"max_rate": -1})


def test_env_is_the_registered_one():
    spec = gym.spec("LorentzPendulum-v0")
    eps = run_episodes(ConstantPolicy(0.0), SCEN[:1])
    assert eps[0].steps == spec.max_episode_steps


class BatchRoundingPolicy(BangPolicy):
    """Like a neural network: batched calls round differently (here: +1e-7) from single-observation calls."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        a, state = super().predict(observation, state, episode_start, deterministic)
        return (a if np.ndim(observation) == 1 else a + np.float32(1e-7)), state


def test_batch_backend_falls_back_to_rows_when_batching_changes_actions():
    scs = SCEN + [Scenario(f"s{i}", 0.7 * i, 0.0003 * i, 0.9 * i + 0.2) for i in range(5)]
    ref = run_episodes(BatchRoundingPolicy(), scs, rollout="single", max_episode_steps=100)
    stats: dict = {}
    auto = run_episodes(BatchRoundingPolicy(), scs, rollout="batch", max_episode_steps=100, stats=stats)
    assert stats == {"batch_predict": False}
    assert [e.to_json() for e in auto] == [e.to_json() for e in ref]
    forced = run_episodes(BatchRoundingPolicy(), scs, rollout="batch", max_episode_steps=100, batch_predict=True)
    assert [e.final_distance for e in forced] != [e.final_distance for e in ref]
    stats = {}
    run_episodes(BangPolicy(), scs, rollout="batch", max_episode_steps=10, stats=stats)
    assert stats == {"batch_predict": True}


def test_evaluate_cli(tmp_path, monkeypatch, capsys):
    import agents.evaluate as ev
    from agents.cli import main

    made = []

    def factory(name, env):
        cfg = env.unwrapped.config
        made.append((name, cfg.action_type, cfg.obs_noise))
        return ConstantPolicy(5, discrete=True) if cfg.action_type == "discrete" else BangPolicy()

    monkeypatch.setattr(ev, "make_policy", factory)
    f = _scenario_file(tmp_path)
    out = tmp_path / "r.json"
    argv = ["evaluate", "--policy", "bang", "--scenarios", str(f), "--out", str(out), "--no-progress"]
    assert main([*argv, "--env-kwargs", '{"obs_noise": 0.01}', "--no-optimal"]) == 0
    doc = json.loads(out.read_text())
    assert made == [("bang", "continuous", 0.01)]
    assert doc["policy"] == "bang" and doc["env_kwargs"] == {"obs_noise": 0.01, "action_type": "continuous"}
    assert doc["scenarios"] == {"file": str(f)} and len(doc["episodes"]) == len(SCEN)
    assert "success" in capsys.readouterr().out
    ref, _ = evaluate(BangPolicy(), SCEN, {"obs_noise": 0.01}, optimal=False)
    assert doc["episodes"] == json.loads(json.dumps(ref["episodes"]))
    # --n / --seed: draws from the env's default distribution
    assert (
        main(
            [
                "evaluate",
                "--policy",
                "bang",
                "--n",
                "3",
                "--seed",
                "5",
                "--out",
                str(out),
                "--no-progress",
                "--no-optimal",
                "--action-type",
                "discrete",
                "--max-episode-steps",
                "20",
            ]
        )
        == 0
    )
    doc = json.loads(out.read_text())
    assert doc["action_type"] == "discrete" and [e["name"] for e in doc["episodes"]] == [
        "draw-000",
        "draw-001",
        "draw-002",
    ]
    assert all(e["steps"] == 20 for e in doc["episodes"])
    with pytest.raises(ValueError, match="contradicts"):
        main([*argv, "--action-type", "discrete", "--env-kwargs", '{"action_type": "continuous"}'])
    with pytest.raises(ValueError, match="JSON object"):
        main([*argv, "--env-kwargs", "[1]"])
    bad = tmp_path / "bad.json"
    bad.write_text('{"scenarios": [{"name": "oops", "theta": 1, "theta_dot": NaN, "target": 0}]}')
    with pytest.raises(ValueError, match=r"scenario #0 \('oops'\).*'theta_dot'"):
        main(["evaluate", "--policy", "bang", "--scenarios", str(bad), "--out", str(out)])


def test_vector_backend_reproduces_the_single_env():
    pytest.importorskip("lorentz_gym.vector")
    scs = SCEN + [Scenario(f"s{i}", 0.7 * i, (-1) ** i * 0.0004 * i, 0.9 * i + 0.2) for i in range(6)]
    scs.append(Scenario("tumble", math.pi, 0.0079, 1.0))  # terminates early; its env then autoresets
    for policy, kw in ((BangPolicy(), {"obs_noise": 0.02}), (CountingStatePolicy(), {"R_scale": 1.1})):
        ref = run_episodes(policy, scs, kw, rollout="single", max_episode_steps=150, keep_trajectories=True)
        got = run_episodes(
            policy, scs, kw, rollout="vector", batch_size=4, max_episode_steps=150, keep_trajectories=True
        )
        for a, b in zip(ref, got, strict=True):
            ja, jb = a.to_json(), b.to_json()
            # the vector env computes rewards on arrays: equal to the last few bits
            assert jb.pop("return") == pytest.approx(ja.pop("return"), rel=1e-12, abs=1e-12)
            assert ja == jb
            for key in a.trajectory:
                if key == "reward":  # the per-step rewards, to the same last few bits as the return
                    np.testing.assert_allclose(b.trajectory[key], a.trajectory[key], rtol=1e-12, atol=1e-12)
                else:
                    assert np.array_equal(a.trajectory[key], b.trajectory[key]), key
    assert any(e.terminated for e in got)


def test_observed_target_is_what_a_policy_decodes():
    from agents.evaluate import observed_target
    from lorentz_gym.task import decode_observation

    env = gym.make("LorentzPendulum-v0", obs_noise=0.05)
    for target in (5 * math.pi / 3, 0.0, 0.05, math.pi, 2 * math.pi - 0.05, 1.234):
        obs, _ = env.reset(seed=1, options={"theta": 2.0, "theta_dot": 0.001, "target": target})
        seen = float(decode_observation(obs, env.unwrapped.config.omega0)[2])
        assert observed_target(target) == seen
        assert abs(math.remainder(seen - target, 2 * math.pi)) < 1e-6


@pytest.mark.parametrize(("name", "action_type"), [("energy-switching", "continuous"), ("paper-switching", "discrete")])
def test_analytic_policy_on_a_scenario_file_exact_and_independent(tmp_path, name, action_type):
    from agents import make_policy

    scs = [
        Scenario("paper", math.pi, 0.0015, 5 * math.pi / 3),
        Scenario("b", 1.0, -0.001, 2.0),
        Scenario("c", 4.0, 0.0005, 0.3),
    ]
    f = save_scenarios(tmp_path / "three.json", scs)
    kw = {"action_type": action_type}
    doc1, _ = evaluate(name, load_scenarios(f), kw, optimal=False)
    doc2, _ = evaluate(name, load_scenarios(f), kw, optimal=False, rollout="single")
    assert doc1["episodes"] == doc2["episodes"]
    # an independent measurement: a plain loop over gym.make with SB3-style predict, and its own capture rule
    env = gym.make("LorentzPendulum-v0", **kw)
    policy = make_policy(name, env)
    for s, ep in zip(scs, doc1["episodes"], strict=True):
        obs, info = env.reset(options=s.reset_options())
        state, start, ds, alphas, ret = None, True, [info["distance"]], [], 0.0
        while True:
            action, state = policy.predict(obs, state=state, episode_start=np.array([start]), deterministic=True)
            start = False
            obs, r, term, trunc, info = env.step(action)
            ds.append(info["distance"])
            alphas.append(info["alpha"])
            ret += r
            if term or trunc:
                break
        inside_from = len(ds)
        while inside_from > 0 and ds[inside_from - 1] <= 0.05:
            inside_from -= 1
        captured = inside_from < len(ds)
        assert ep["success"] == (captured and not term)
        assert ep["capture_time_s"] == (30.0 * inside_from if captured else None)
        assert ep["final_distance"] == ds[-1] and ep["return"] == pytest.approx(ret, rel=1e-12)
        assert ep["switches"] == sum(a != b for a, b in zip(alphas[1:], alphas[:-1], strict=True))
        assert ep["mean_abs_alpha"] == pytest.approx(np.mean(np.abs(alphas)), rel=1e-12)


# -- issue 10: one rollout loop, one success rule, rollout= vocabulary -------------------------------
def test_rollout_keyword_and_deprecated_backend():
    import agents.evaluate as ev

    scs = SCEN[:2]
    ref = run_episodes(BangPolicy(), scs, rollout="single", max_episode_steps=40)
    for mode in ev.ROLLOUTS:
        with pytest.warns(DeprecationWarning, match="rollout="):
            old = run_episodes(BangPolicy(), scs, backend=mode, max_episode_steps=40)
        assert [e.to_json() for e in old] == [e.to_json() for e in ref]
    with pytest.warns(DeprecationWarning):
        doc, _ = evaluate(BangPolicy(), scs, optimal=False, backend="vector", max_episode_steps=40)
    assert doc["rollout"] == "vector" and doc["backend"] == "vector"  # the old key stays for one release
    doc, _ = evaluate(BangPolicy(), scs, optimal=False, rollout="single", max_episode_steps=40)
    assert doc["rollout"] == "single"
    with pytest.raises(ValueError, match="contradicts"), pytest.warns(DeprecationWarning):
        run_episodes(BangPolicy(), scs, rollout="single", backend="batch")
    with pytest.raises(ValueError, match="rollout"):
        run_episodes(BangPolicy(), scs, rollout="gpu")


def test_one_lockstep_loop_serves_every_rollout(monkeypatch):
    import agents.evaluate as ev
    import agents.rollouts as ro

    calls: list[str] = []
    real = ro._lockstep

    def counting(policy, scenarios, seeds, stepper, *args, **kwargs):
        calls.append(type(stepper).__name__)
        return real(policy, scenarios, seeds, stepper, *args, **kwargs)

    monkeypatch.setattr(ro, "_lockstep", counting)
    for mode in ev.ROLLOUTS:
        run_episodes(BangPolicy(), SCEN[:2], rollout=mode, max_episode_steps=10)
    assert calls == ["_SingleEnvs", "_SingleEnvs", "_SingleEnvs", "_VectorEnv"]


def test_make_policy_is_the_package_one():
    import agents
    import agents.evaluate as ev

    assert ev.make_policy is agents.make_policy  # no pass-through wrapper


def test_cli_rollout_and_deprecated_backend_flag(tmp_path, capsys):
    from agents.cli import main

    out = tmp_path / "r.json"
    base = ["evaluate", "--policy", "energy-switching", "--n", "2", "--no-optimal", "--no-progress"]
    base += ["--max-episode-steps", "20", "--out", str(out)]
    assert main([*base, "--rollout", "vector"]) == 0
    new = json.loads(out.read_text())
    assert new["rollout"] == "vector"
    assert main([*base, "--backend", "vector"]) == 0
    assert "--backend is deprecated" in capsys.readouterr().err
    old = json.loads(out.read_text())
    assert old["episodes"] == new["episodes"] and old["rollout"] == "vector"


@pytest.mark.parametrize(("name", "action_type"), [("energy-switching", "continuous"), ("paper-switching", "discrete")])
def test_measure_success_rate_is_the_evaluate_rule(monkeypatch, name, action_type):
    """measure.success_rate and lorentz-gym evaluate give the same success flag on the same episodes."""
    import agents.scoring as scoring
    from agents.policies import measure

    calls = []
    real = scoring.capture_step

    def counting(d, tol):
        calls.append(len(d))
        return real(d, tol)

    monkeypatch.setattr(scoring, "capture_step", counting)
    steps = 70  # about the energy-switching median capture step (~71 with the arc across the pole): both outcomes occur
    m = measure.success_rate(name, action_type, 16, 11, steps=steps, per_episode=True)
    assert calls and all(n == steps + 1 for n in calls)  # the one rule, on d_0..d_T
    per = m["per_episode"]
    scs = [
        Scenario(f"m{i}", th, thd, tg)
        for i, (th, thd, tg) in enumerate(zip(per["theta"], per["theta_dot"], per["target"], strict=True))
    ]
    doc, eps = evaluate(name, scs, {"action_type": action_type}, optimal=False, max_episode_steps=steps)
    assert [e.success for e in eps] == per["success"]
    assert [None if e.capture_time_s is None or not e.success else round(e.capture_time_s / 30.0) for e in eps] == [
        c for c in per["capture_step"]
    ]
    assert doc["summary"]["success_rate"] == m["success_rate"]
    if name == "energy-switching":
        assert 0 < sum(per["success"]) < len(scs)  # the comparison covers both outcomes


def test_a_retrained_agent_does_not_resume_an_older_agents_episodes(tmp_path):
    """A learned policy's stream header holds its files' SHA-256: other files refuse to resume; the same files do."""
    from agents.evaluate import policy_files
    from agents.learned import load_learned_policy
    from agents.policies import make_policy

    env = gym.make("LorentzPendulum-v0", action_type="discrete")
    scs = [Scenario(f"s{i}", 0.5 + 0.6 * i, 0.0, 0.3 + 0.8 * i) for i in range(3)]
    kw = {"action_type": "discrete"}
    stream = tmp_path / "run.partial.jsonl"
    args = dict(policy_name="ppo", optimal=False, max_episode_steps=20, progress=False, partial=stream)
    shipped = load_learned_policy("ppo", env)
    files = policy_files(shipped)
    assert files is not None and set(files) == {"model", "vecnormalize"} and all(len(h) == 64 for h in files.values())
    assert policy_files(make_policy("energy-switching", env)) is None
    first, _ = evaluate("ppo", scs, kw, **args)  # by name: the shipped agent's files go into the header
    lines = stream.read_text().splitlines()
    assert json.loads(lines[0])["settings"]["policy_files_sha256"] == files and len(lines) == 1 + len(scs)
    stream.write_text("\n".join(lines[:2]) + "\n")  # as if interrupted after the first episode
    # "retrained" files (other hashes) do not resume that stream
    shipped.manifest = dict(
        shipped.manifest, files={k: dict(v, sha256="0" * 64) for k, v in shipped.manifest["files"].items()}
    )
    with pytest.raises(ValueError, match="other settings"):
        evaluate(shipped, scs, kw, **args)
    # the same files resume it and give the uninterrupted run's episodes
    again, _ = evaluate("ppo", scs, kw, **args)
    assert again["resumed_episodes"] == 1 and again["episodes"] == first["episodes"]
