"""Env-steps per second of LorentzPendulum-v0: single env, native vector env, SB3 adapter.

Usage::

    python benchmarks/throughput.py            # full run, writes benchmarks/results/throughput.md
    python benchmarks/throughput.py --quick    # a short run (fewer repeats, N up to 4096)

(a) the single env through ``gym.make`` (the default ``backend="reference"`` and
``backend="numba"``) against Gymnasium's ``Pendulum-v1``; (b) the
native vector env at N in {1, 64, 1024, 4096, 65536} against ``SyncVectorEnv`` of our own
env and against Gymnasium's native ``CartPoleVectorEnv``; (c) SB3 PPO's fps with
``make_sb3_vec_env`` against ``DummyVecEnv`` at n_envs = 16. Every comparison is
interleaved (A, B, A, B, ...) and repeated; the tables give medians. The numbers depend on
the machine and its load: the results file records both.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lorentz_gym
from lorentz_gym import fast

RESULTS = Path(__file__).resolve().parent / "results" / "throughput.md"


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version(), "numpy": np.__version__, "gymnasium": gym.__version__}
    for name in ("numba", "stable_baselines3", "torch"):
        try:
            out[name] = __import__(name).__version__
        except ImportError:
            out[name] = "not installed"
    return out


def _time_block(step: Callable[[], Any], n_calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n_calls):
        step()
    return time.perf_counter() - t0


def _interleaved(cases: dict[str, tuple[Callable[[], Any], int, int]], repeats: int) -> dict[str, float]:
    """Median env-steps/s per case; ``cases[name] = (one_call, env_steps_per_call, calls_per_block)``."""
    rates: dict[str, list[float]] = {name: [] for name in cases}
    for step, _, _ in cases.values():  # warm-up (compilation, caches)
        for _ in range(3):
            step()
    for _ in range(repeats):
        for name, (step, per_call, calls) in cases.items():
            rates[name].append(per_call * calls / _time_block(step, calls))
    return {name: statistics.median(r) for name, r in rates.items()}


def _single_env_stepper(env_id: str, seed: int = 0, **kwargs: Any) -> Callable[[], Any]:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(997)]
    state = {"k": 0}

    def step() -> None:
        k = state["k"]
        state["k"] = (k + 1) % len(actions)
        _, _, terminated, truncated, _ = env.step(actions[k])
        if terminated or truncated:
            env.reset()

    return step


def _vector_stepper(venv: gym.vector.VectorEnv, seed: int = 0) -> Callable[[], Any]:
    venv.reset(seed=seed)
    venv.action_space.seed(seed)
    actions = [venv.action_space.sample() for _ in range(7)]
    state = {"k": 0}

    def step() -> None:
        k = state["k"]
        state["k"] = (k + 1) % len(actions)
        venv.step(actions[k])

    return step


def _calls_for(seconds_per_call: float, target_s: float) -> int:
    return max(1, int(target_s / max(seconds_per_call, 1e-9)))


#: The rows of part (a): our single env with each backend, and Gymnasium's Pendulum-v1.
PYTHON_ROW = "LorentzPendulum-v0 (backend='python', the default)"
NUMBA_ROW = "LorentzPendulum-v0 (backend='numba')"


def bench_single(repeats: int, block_s: float) -> tuple[dict[str, float], float | None]:
    """(median steps/s per env, seconds the first ``gym.make(..., backend='numba')`` took, or None)."""
    compile_s = None
    cases: dict[str, tuple[Callable[[], Any], int, int]] = {}
    calls = _calls_for(15e-6, block_s)
    if fast.AVAILABLE:
        t0 = time.perf_counter()
        numba_step = _single_env_stepper("LorentzPendulum-v0", backend="numba")  # numba import + compile
        compile_s = time.perf_counter() - t0
        cases[NUMBA_ROW] = (numba_step, 1, calls)
    cases[PYTHON_ROW] = (_single_env_stepper("LorentzPendulum-v0"), 1, calls)
    cases["Pendulum-v1"] = (_single_env_stepper("Pendulum-v1"), 1, calls)
    return _interleaved(cases, repeats), compile_s


def bench_vector(ns: list[int], repeats: int, block_s: float, sync_max: int) -> list[dict[str, Any]]:
    rows = []
    for n in ns:
        cases: dict[str, tuple[Callable[[], Any], int, int]] = {}
        ours = gym.make_vec("LorentzPendulum-v0", num_envs=n)
        step = _vector_stepper(ours)
        t = _time_block(step, 3) / 3
        cases[f"native ({ours.backend})"] = (step, n, _calls_for(t, block_s))
        if n == 4096:  # the "default physics" had 3 substeps; the default is now 4
            three = gym.make_vec("LorentzPendulum-v0", num_envs=n, substeps=3)
            step = _vector_stepper(three)
            t = _time_block(step, 3) / 3
            cases[f"native ({ours.backend}, substeps=3)"] = (step, n, _calls_for(t, block_s))
        if ours.backend != "reference":
            ref = gym.make_vec("LorentzPendulum-v0", num_envs=n, backend="reference")
            step = _vector_stepper(ref)
            t = _time_block(step, 2) / 2
            cases["native (numpy)"] = (step, n, _calls_for(t, block_s))
        if n <= sync_max:
            sync = gym.make_vec("LorentzPendulum-v0", num_envs=n, vectorization_mode="sync")
            step = _vector_stepper(sync)
            t = _time_block(step, 1)
            cases["SyncVectorEnv"] = (step, n, _calls_for(t, block_s))
        cart = gym.make_vec("CartPole-v1", num_envs=n, vectorization_mode="vector_entry_point")
        step = _vector_stepper(cart)
        t = _time_block(step, 3) / 3
        cases["CartPoleVectorEnv"] = (step, n, _calls_for(t, block_s))
        med = _interleaved(cases, repeats)
        rows.append({"N": n, **med})
        print(f"N={n}: " + ", ".join(f"{k} {v:,.0f}/s" for k, v in med.items()), flush=True)
    return rows


def bench_sb3(n_envs: int, timesteps: int, repeats: int) -> dict[str, float] | None:
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import DummyVecEnv
    except ImportError:
        return None

    def fps(make_env: Callable[[], Any]) -> float:
        env = make_env()
        model = PPO("MlpPolicy", env, n_steps=256, batch_size=1024, n_epochs=1, seed=0, verbose=0, device="cpu")
        t0 = time.perf_counter()
        model.learn(total_timesteps=timesteps)
        return model.num_timesteps / (time.perf_counter() - t0)

    makers = {
        "make_sb3_vec_env": lambda: lorentz_gym.make_sb3_vec_env(n_envs, seed=0),
        "DummyVecEnv": lambda: DummyVecEnv([lambda: gym.make("LorentzPendulum-v0") for _ in range(n_envs)]),
    }
    fps(makers["make_sb3_vec_env"])  # warm-up (numba compile, torch init)
    out: dict[str, list[float]] = {k: [] for k in makers}
    for _ in range(repeats):
        for name, make in makers.items():
            out[name].append(fps(make))
    return {k: statistics.median(v) for k, v in out.items()}


def bench_sin(n: int = 4096) -> dict[str, float]:
    """Values/s of numpy's float64 sin and of the vector env's polynomial sin (numba), at n values."""
    x = np.random.default_rng(0).uniform(0, 2 * np.pi, n)
    out = {"numpy sin": n * 200 / _time_block(lambda: np.sin(x), 200)}
    if fast.AVAILABLE:
        import numba

        fsin = numba.njit(fast.fast_sin)

        @numba.njit
        def sins(v: np.ndarray) -> np.ndarray:
            r = np.empty_like(v)
            for i in range(v.shape[0]):
                r[i] = fsin(v[i])
            return r

        sins(x)
        out["polynomial sin (numba)"] = n * 200 / _time_block(lambda: sins(x), 200)
    return out


def _fmt(x: float) -> str:
    return f"{x:,.0f}"


def write_results(path: Path, meta: dict[str, Any], single: dict, vector: list[dict], sb3: dict | None, sin: dict):
    cfg = lorentz_gym.EnvConfig()
    lines = [
        "# Throughput of LorentzPendulum-v0",
        "",
        f"Generated by `{meta['command']}` on {meta['date']} (UTC).",
        "",
        f"* Machine: {meta['cpu']}, {meta['cores']} logical cores; load average {meta['load_start']} at the start, "
        f"{meta['load_end']} at the end. {meta['note']}",
        "* Versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()),
        f"* Env defaults: dt = {cfg.dt:g} s, substeps = {cfg.substeps} (RK4 steps per env-step), "
        f"vector backend `{meta['backend']}`. Medians of {meta['repeats']} interleaved repeats, env-steps per second.",
        "",
        "## (a) Single env through `gym.make`",
        "",
        "Each env through `gym.make(...)` with its registered wrappers (TimeLimit, OrderEnforcing, "
        "PassiveEnvChecker), random actions, reset at episode end; the three are interleaved in one run.",
        "",
        "| env | steps/s | ratio to Pendulum-v1 |",
        "|---|---:|---:|",
    ]
    for name, rate in single.items():
        lines.append(f"| {name} | {_fmt(rate)} | {rate / single['Pendulum-v1']:.2f} |")
    lines.append("")
    if meta["single_compile_s"] is None:
        lines.append("numba is not installed: the `backend='numba'` row was not run.")
    else:
        lines.append(
            f"`backend='numba'` compiles its step on the first env of each process: the first "
            f"`gym.make('LorentzPendulum-v0', backend='numba')` here took {meta['single_compile_s']:.1f} s "
            "(numba import and compilation), once per process. That is why the default stays 'python'."
        )
    lines += [
        "",
        "## (b) Vector envs",
        "",
        "`native` is `gym.make_vec('LorentzPendulum-v0', num_envs=N)`; `SyncVectorEnv` is "
        "`vectorization_mode='sync'` over our single env; `CartPoleVectorEnv` is "
        "`gym.make_vec('CartPole-v1', num_envs=N, vectorization_mode='vector_entry_point')` (one Euler step, "
        "no info).",
        "",
    ]
    cols = [c for c in vector[0] if c != "N"]
    for row in vector[1:]:
        cols += [c for c in row if c != "N" and c not in cols]
    native = f"native ({meta['backend']})"
    lines.append("| N | " + " | ".join(cols) + " | native / Sync | native / CartPole |")
    lines.append("|---:|" + "---:|" * (len(cols) + 2))
    for row in vector:
        cells = [_fmt(row[c]) if c in row else "not run" for c in cols]
        sync = f"{row[native] / row['SyncVectorEnv']:.3g}x" if "SyncVectorEnv" in row else "n/a"
        cart = f"{row[native] / row['CartPoleVectorEnv']:.2f}"
        lines.append(f"| {row['N']} | " + " | ".join(cells) + f" | {sync} | {cart} |")
    lines += ["", f"SyncVectorEnv is not run above N = {meta['sync_max']} (it would take minutes per repeat)."]
    for row in vector:
        three = f"native ({meta['backend']}, substeps=3)"
        if three in row:
            lines.append(
                f"With substeps = 3 (dt / substeps = 10 s) at N = {row['N']}: {_fmt(row[three])} steps/s, "
                f"{row[three] / row['CartPoleVectorEnv']:.2f} x CartPoleVectorEnv."
            )
    lines += ["", "## (c) SB3 PPO at n_envs = 16", ""]
    if sb3 is None:
        lines.append("stable-baselines3 is not installed; not run.")
    else:
        lines += [
            f"PPO('MlpPolicy', n_steps=256, batch_size=1024, n_epochs=1), {meta['ppo_timesteps']} timesteps per run; "
            "fps = timesteps / wall time of `learn()` (rollouts and updates).",
            "",
            "| VecEnv | fps | ratio |",
            "|---|---:|---:|",
        ]
        for name, rate in sb3.items():
            lines.append(f"| {name} | {_fmt(rate)} | {rate / sb3['DummyVecEnv']:.2f} |")
    lines += ["", "## The sin/cos limit", ""]
    row = next((r for r in vector if r["N"] == 4096), vector[-1])
    per_step_ns = 1e9 / row[native]
    sin_ns = 1e9 / sin["numpy sin"]
    naive = 8 * cfg.substeps
    text = (
        f"At N = {row['N']} one env-step of the native env costs {per_step_ns:.0f} ns, the time of "
        f"{per_step_ns / sin_ns:.1f} numpy float64 sin evaluations ({_fmt(sin['numpy sin'])} values/s here). A "
        f"naive batched RK4 needs {naive} sin/cos per env-step ({cfg.substeps} substeps x 4 stages x 2), plus about "
        "20 more transcendental calls for the observation, reward and info, i.e. at least "
        f"{(naive + 20) * sin_ns:.0f} ns with numpy's sin."
    )
    if "polynomial sin (numba)" in sin:
        text += (
            f" The env's branch-free polynomial sin runs at {_fmt(sin['polynomial sin (numba)'])} values/s in a "
            "vectorized numba loop; the RK4 stages get their sin/cos by angle addition from one sin/cos per step."
        )
    lines += [text, ""]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short run: 3 repeats, N up to 4096, short PPO")
    parser.add_argument("--out", type=Path, default=RESULTS, help=f"results file (default {RESULTS})")
    parser.add_argument("--note", default="", help="a sentence about the conditions (e.g. 'loaded shared machine')")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    repeats = 3 if args.quick else 7
    block_s = 0.1 if args.quick else 0.25
    ns = [1, 64, 1024, 4096] if args.quick else [1, 64, 1024, 4096, 65536]
    sync_max = 1024 if args.quick else 4096
    ppo_timesteps = 4096 if args.quick else 16384
    meta: dict[str, Any] = {
        "command": "python benchmarks/throughput.py" + (" --quick" if args.quick else ""),
        "date": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "load_start": _load(),
        "versions": _versions(),
        "repeats": repeats,
        "sync_max": sync_max,
        "ppo_timesteps": ppo_timesteps,
        "backend": fast.backend_name("auto"),
        "note": args.note,
    }
    print(f"{meta['cpu']}, {meta['cores']} cores, load {meta['load_start']}", flush=True)
    single, meta["single_compile_s"] = bench_single(repeats, block_s)
    print("single: " + ", ".join(f"{k} {v:,.0f}/s" for k, v in single.items()), flush=True)
    if meta["single_compile_s"] is not None:
        print(f"single, backend='numba': first gym.make took {meta['single_compile_s']:.1f} s", flush=True)
    vector = bench_vector(ns, repeats, block_s, sync_max)
    sin = bench_sin()
    sb3 = bench_sb3(16, ppo_timesteps, 2 if args.quick else 3)
    if sb3:
        print("sb3: " + ", ".join(f"{k} {v:,.0f} fps" for k, v in sb3.items()), flush=True)
    meta["load_end"] = _load()
    write_results(args.out, meta, single, vector, sb3, sin)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
