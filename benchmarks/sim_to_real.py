"""Sim-to-real: every policy on the planar model (``LorentzPendulum-v0``) vs the 3-D plant (``LorentzDumbbell3D-v0``).

``python benchmarks/sim_to_real.py`` rolls each policy (paper-switching, energy-switching, optimal and
each shipped learned agent, both action types where they exist) out on one scenario suite (default
``quick``) through :func:`agents.evaluate.evaluate` (the one rollout loop and the one success rule),
on the planar env and on the 3-D plant at dipole tilts 0, 2, 9.5 and 11.5 deg. The 3-D success
needs the rod within ``out_of_plane_bound`` (10 deg) of the orbit plane from the capture step on;
"in-plane" is the same rule on the distance alone. Episode ``i`` resets with ``seed + i``: on the
3-D plant that seed draws the dipole's longitude ``L ~ U[0, 2 pi)``.

It also measures the 3-D integrator against the DOP853 truth model (:mod:`agents.truth_spatial`)
and against v0 at zero tilt (the numbers quoted in :mod:`lorentz_gym.spatial`'s docstring).

Writes ``sim-to-real.md``, ``sim-to-real.json`` and ``sim-to-real-episode.png`` (one episode's in-plane
and out-of-plane motion) into ``--out-dir`` (default ``benchmarks/results``). ``--accuracy-only``
prints the accuracy section and writes nothing.
"""

from __future__ import annotations

import argparse
import math
import shlex
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # `python benchmarks/sim_to_real.py` from anywhere in a checkout
    sys.path.insert(0, str(ROOT))

from agents.benchmark import versions  # noqa: E402
from agents.evaluate import evaluate  # noqa: E402
from agents.learned import ALGOS  # noqa: E402
from agents.outputs import check_output_dir, write_json  # noqa: E402
from agents.scenarios import load_scenarios, scenario_source  # noqa: E402
from agents.scoring import is_success  # noqa: E402
from agents.sim_to_real_report import success_table  # noqa: E402

PLANAR_ID = "LorentzPendulum-v0"
SPATIAL_ID = "LorentzDumbbell3D-v0"
ACTION_TYPES = ("continuous", "discrete")
POLICIES = ("paper-switching", "energy-switching", "optimal", *ALGOS)
TILTS = (0.0, 2.0, 9.5, 11.5)
#: (key, label, env id, extra env kwargs)
PLANTS: tuple[tuple[str, str, str, dict[str, Any]], ...] = (
    ("planar", "planar v0", PLANAR_ID, {}),
    *((f"3d-{t:g}", f"3-D {t:g}°", SPATIAL_ID, {"dipole_tilt": t}) for t in TILTS),
)


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def rows() -> list[tuple[str, str]]:
    """(policy, action type) pairs: the analytic and optimal policies both ways, the learned as shipped."""
    return [(p, at) for p in POLICIES for at in ACTION_TYPES if at in ALGOS.get(p, ACTION_TYPES)]


# -- integrator accuracy ---------------------------------------------------------------------------
def accuracy() -> dict[str, Any]:
    """The 3-D env against DOP853 (one orbit from the paper's start at alpha = 3) and against v0 at zero tilt."""
    import gymnasium as gym

    import lorentz_gym  # noqa: F401
    from agents.truth_spatial import simulate_spatial
    from lorentz_gym.physics import SatelliteParams

    p = SatelliteParams()
    out: dict[str, Any] = {"truth": []}
    steps = int(round(p.orbital_period / 30.0))
    for tilt in (9.5, 11.5):
        for substeps in (4, 8):
            env = gym.make(SPATIAL_ID, dipole_tilt=tilt, substeps=substeps).unwrapped
            opts = {"theta": math.pi, "theta_dot": 0.0015, "target": 0.0, "dipole_longitude": 0.0}
            info = env.reset(seed=0, options=opts)[1]
            rec = [info]
            t0 = time.perf_counter()
            for _ in range(steps):
                rec.append(env.step(np.array([1.0], dtype=np.float32))[4])
            wall = time.perf_counter() - t0
            t = np.array([r["time"] for r in rec])
            s = simulate_spatial(p, math.pi, 0.0015, t, 3.0, dipole_tilt=tilt, dipole_longitude=0.0)
            th = np.array([r["theta"] for r in rec])
            be = np.array([r["out_of_plane"] for r in rec])
            out["truth"].append(
                {
                    "dipole_tilt": tilt,
                    "substeps": substeps,
                    "steps": steps,
                    "max_theta_error_rad": float(np.max(np.abs((th - s.theta + math.pi) % (2 * math.pi) - math.pi))),
                    "max_out_of_plane_error_rad": float(np.max(np.abs(be - s.out_of_plane))),
                    "max_theta_dot_error_omega0": float(
                        np.max(np.abs(np.array([r["theta_dot"] for r in rec]) - s.theta_dot)) / p.omega0
                    ),
                    "max_abs_out_of_plane_deg": float(np.degrees(np.max(np.abs(be)))),
                    "env_ms_per_step": 1e3 * wall / steps,
                }
            )
    phys = SatelliteParams.physical()
    e3 = gym.make(SPATIAL_ID, params=phys, dipole_tilt=0.0).unwrapped
    v0 = gym.make(PLANAR_ID, params=phys).unwrapped
    rng = np.random.default_rng(0)
    worst = worst_beta = 0.0
    for _ in range(5):
        opts = {"theta": rng.uniform(0, 2 * math.pi), "theta_dot": rng.uniform(-2, 2) * phys.omega0, "target": 1.0}
        e3.reset(seed=0, options={**opts, "dipole_longitude": rng.uniform(0, 2 * math.pi)})
        v0.reset(seed=0, options=opts)
        for _ in range(100):
            a = np.array([rng.uniform(-1, 1)], dtype=np.float32)
            i3, iv = e3.step(a)[4], v0.step(a)[4]
            worst_beta = max(worst_beta, abs(i3["out_of_plane"]))
        worst = max(worst, abs((i3["theta"] - iv["theta"] + math.pi) % (2 * math.pi) - math.pi))
    out["zero_tilt_vs_v0"] = {
        "episodes": 5,
        "steps": 100,
        "max_theta_error_rad_after_100_steps": worst,
        "max_abs_out_of_plane_rad": worst_beta,
    }
    return out


def _zero_crossing(t: np.ndarray, b: np.ndarray, i: int) -> float:
    """The time (s) where ``b`` crosses zero between samples ``i`` and ``i + 1`` (linear interpolation)."""
    return float(t[i] - b[i] * (t[i + 1] - t[i]) / (b[i + 1] - b[i]))


def out_of_plane_mode() -> dict[str, Any]:
    """The out-of-plane libration period at zero tilt for a few (theta, alpha) equilibria, measured vs predicted.

    Linearizing the 3-D plant about the rod in the plane at (theta, alpha) (held constant), the
    out-of-plane angle obeys ``beta'' = -(n^2 (1 + 3 cos^2 theta) + alpha R cos theta) beta``
    (gravity gradient, orbital rotation, Lorentz force). At a hold equilibrium alpha* = -2 cos theta*
    this is ``n^2`` for every target: the period is the orbit's. The tilted dipole's in-plane part
    turns at ``n - omega_E`` in the orbit frame, close to that resonance.
    """
    import gymnasium as gym

    import lorentz_gym  # noqa: F401
    from lorentz_gym.physics import SatelliteParams

    p = SatelliteParams.physical()
    n2, orbit_s = p.mean_motion**2, p.orbital_period
    out = []
    for theta, alpha in ((0.0, 0.0), (0.0, -1.0), (math.pi, 2.0), (5.0 * math.pi / 3.0, -1.0)):
        env = gym.make(SPATIAL_ID, dipole_tilt=0.0, params=p).unwrapped
        env.reset(seed=0, options={"theta": theta, "theta_dot": 0.0, "target": theta, "out_of_plane": 1e-3})
        t, b = [], []
        for _ in range(200):
            info = env.step(np.array([alpha / 3.0], dtype=np.float32))[4]
            t.append(info["time"])
            b.append(info["out_of_plane"])
        t, b = np.array(t), np.array(b)
        down = np.flatnonzero((b[:-1] > 0) & (b[1:] <= 0))  # beta starts at +1e-3: first downward crossings
        up = np.flatnonzero((b[:-1] < 0) & (b[1:] >= 0))
        measured = 2.0 * (_zero_crossing(t, b, up[0]) - _zero_crossing(t, b, down[0]))  # twice the first half
        omega2 = n2 * (1.0 + 3.0 * math.cos(theta) ** 2) + alpha * p.R * math.cos(theta)
        out.append(
            {
                "theta": theta,
                "alpha": alpha,
                "hold_equilibrium": abs(alpha + 2.0 * math.cos(theta)) < 1e-12,
                "measured_period_orbits": measured / orbit_s,
                "predicted_period_orbits": 2.0 * math.pi / math.sqrt(omega2) / orbit_s,
            }
        )
    n = p.mean_motion
    forcing = {"field_period_in_orbit_frame_orbits": n / (n - p.omega_earth), "detuning": p.omega_earth / n}
    return {"modes": out, **forcing}


def mode_lines(mode: Mapping[str, Any]) -> list[str]:
    """The out-of-plane mode section (markdown)."""
    lines = [
        "| θ (rad) | α | hold equilibrium (α = −2 cos θ) | measured period (orbits) | predicted (orbits) |",
        "|---|---|---|---|---|",
    ]
    for m in mode["modes"]:
        lines.append(
            f"| {m['theta']:.4g} | {m['alpha']:g} | {'yes' if m['hold_equilibrium'] else 'no'} "
            f"| {m['measured_period_orbits']:.3f} | {m['predicted_period_orbits']:.3f} |"
        )
    lines += [
        "",
        "Zero tilt, α held, from β = 1e-3 rad (the 5π/3 saddle diverges in-plane after the first swing; the "
        "first period is measured). Predicted: β'' = −(n²(1 + 3 cos²θ) + αR cos θ) β, which is n² at every hold "
        "equilibrium. The tilted field's in-plane part turns once per "
        f"{mode['field_period_in_orbit_frame_orbits']:.3f} orbits in the orbit frame (n − ω_E), so it drives "
        f"the out-of-plane mode of a held target {100 * mode['detuning']:.1f} % off resonance.",
    ]
    return lines


def accuracy_lines(acc: Mapping[str, Any]) -> list[str]:
    """The accuracy section (markdown)."""
    lines = [
        "| tilt (deg) | RK4 substeps per 30 s | max θ error (rad) | max β error (rad) "
        "| max θ' error (ω0) | max \\|β\\| (deg) | env ms/step |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in acc["truth"]:
        lines.append(
            f"| {r['dipole_tilt']:g} | {r['substeps']} | {r['max_theta_error_rad']:.2g} "
            f"| {r['max_out_of_plane_error_rad']:.2g} | {r['max_theta_dot_error_omega0']:.2g} "
            f"| {r['max_abs_out_of_plane_deg']:.1f} | {r['env_ms_per_step']:.2f} |"
        )
    z = acc["zero_tilt_vs_v0"]
    lines += [
        "",
        f"One orbit ({acc['truth'][0]['steps']} steps) from the paper's start (π, 0.0015 rad/s) at α = 3, L = 0, "
        "against `agents.truth_spatial` (DOP853, rtol = atol = 1e-12). At zero tilt, against `LorentzPendulum-v0` "
        f"with `SatelliteParams.physical()` ({z['episodes']} random starts, {z['steps']} random actions each): "
        f"θ differs by at most {z['max_theta_error_rad_after_100_steps']:.2g} rad after {z['steps']} steps and "
        f"|β| stays at {z['max_abs_out_of_plane_rad']:.2g} rad.",
    ]
    return lines


# -- the sim-to-real runs ---------------------------------------------------------------------------
def _episode_row(e: Any, tol: float) -> dict[str, Any]:
    tr = e.trajectory
    beta = tr.get("out_of_plane")
    return {
        "name": e.name,
        "success": bool(e.success),
        "in_plane_success": bool(is_success(tr["distance"], e.terminated, tol)),
        "capture_time_s": e.capture_time_s,
        "terminated": bool(e.terminated),
        "final_distance": e.final_distance,
        "max_abs_out_of_plane_rad": None if beta is None else float(np.max(np.abs(beta))),
    }


def _summary(eps: Sequence[Mapping[str, Any]], orbit_s: float) -> dict[str, Any]:
    times = [e["capture_time_s"] for e in eps if e["success"]]
    betas = [e["max_abs_out_of_plane_rad"] for e in eps if e["max_abs_out_of_plane_rad"] is not None]
    return {
        "episodes": len(eps),
        "successes": sum(e["success"] for e in eps),
        "in_plane_successes": sum(e["in_plane_success"] for e in eps),
        "tumbled": sum(e["terminated"] for e in eps),
        "median_capture_orbits": float(np.median(times)) / orbit_s if times else None,
        "p90_capture_orbits": float(np.percentile(times, 90)) / orbit_s if times else None,
        "max_abs_out_of_plane_deg": float(np.degrees(max(betas))) if betas else None,
        "median_max_abs_out_of_plane_deg": float(np.degrees(np.median(betas))) if betas else None,
    }


def run(scenario_file: str, seed: int, only: Sequence[str] | None = None) -> dict[str, Any]:
    """Every (policy, action type) on every plant; per-episode rows, summaries and the figure's trajectories."""
    from lorentz_gym.config import EnvConfig

    scenarios = load_scenarios(scenario_file)
    cfg = EnvConfig()
    orbit_s, tol = cfg.params.orbital_period, cfg.success_tolerance
    results: dict[str, Any] = {}
    traces: dict[str, Any] = {}
    for name, at in rows():
        if only and name not in only:
            continue
        for key, _, env_id, extra in PLANTS:
            kw = {"action_type": at, **extra}
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # the learned agents' "setting differs" notes
                _, eps = evaluate(name, scenarios, kw, optimal=False, env_id=env_id, seed=seed, keep_trajectories=True)
            wall = time.perf_counter() - t0
            ep_rows = [_episode_row(e, tol) for e in eps]
            results[f"{name}/{at}/{key}"] = {
                "policy": name,
                "action_type": at,
                "plant": key,
                "env_id": env_id,
                "env_kwargs": kw,
                "wall_time_s": wall,
                "summary": _summary(ep_rows, orbit_s),
                "episodes": ep_rows,
            }
            if name == "energy-switching" and at == "continuous":
                tr = eps[0].trajectory
                traces[key] = {
                    "scenario": eps[0].name,
                    "time_s": tr["time"].tolist(),
                    "theta": tr["theta"].tolist(),
                    "out_of_plane": None if "out_of_plane" not in tr else tr["out_of_plane"].tolist(),
                }
            s = results[f"{name}/{at}/{key}"]["summary"]
            _log(f"{name}/{at}/{key}: {s['successes']}/{s['episodes']} ({wall:.1f} s)")
    return {"runs": results, "traces": traces, "episodes_per_run": len(scenarios)}


# -- outputs ---------------------------------------------------------------------------------------------
def _f(x: Any, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def tables(result: Mapping[str, Any]) -> list[str]:
    """The three tables (success, median capture, largest out-of-plane angle): policy rows x plant columns."""
    runs = result["runs"]
    keys = [(n, a) for n, a in rows() if f"{n}/{a}/planar" in runs]
    plants = [key for key, *_ in PLANTS]
    head, sep = success_table(runs, plants, [])
    out = ["### Success (captured and held; 3-D: also |β| ≤ 10°), in-plane rule alone in brackets", ""]
    out += success_table(runs, plants, keys)
    out += ["", "### Median capture time of the successes (orbits)", "", head, sep]
    for n, a in keys:
        cells = [_f(runs[f"{n}/{a}/{key}"]["summary"]["median_capture_orbits"], ".2f") for key, *_ in PLANTS]
        out.append(f"| {n} | {a} | " + " | ".join(cells) + " |")
    out += ["", "### Largest out-of-plane angle |β| over the episodes (deg), median of the episodes' largest", "", head]
    out.append(sep)
    for n, a in keys:
        cells = []
        for key, *_ in PLANTS:
            s = runs[f"{n}/{a}/{key}"]["summary"]
            big = s["max_abs_out_of_plane_deg"]
            cells.append("-" if big is None else f"{big:.1f} ({s['median_max_abs_out_of_plane_deg']:.1f})")
        out.append(f"| {n} | {a} | " + " | ".join(cells) + " |")
    return out


def plot_episode(result: Mapping[str, Any], path: Path) -> Path:
    """Energy-switching (continuous) on the first scenario: theta(t) on each plant, beta(t) on the 3-D ones."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    traces = result["traces"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    labels = {key: label for key, label, _, _ in PLANTS}
    from lorentz_gym.physics import SatelliteParams

    orbit_s = SatelliteParams().orbital_period
    colors = {key: f"C{i}" for i, (key, *_) in enumerate(PLANTS)}
    for key, tr in traces.items():
        t = np.asarray(tr["time_s"]) / orbit_s
        ax1.plot(t, np.unwrap(np.asarray(tr["theta"])), label=labels[key], color=colors[key])
        if tr["out_of_plane"] is not None:
            ax2.plot(t, np.degrees(tr["out_of_plane"]), label=labels[key], color=colors[key])
    ax1.set_ylabel("in-plane θ (rad, unwrapped)")
    ax2.set_ylabel("out-of-plane β (deg)")
    ax2.axhline(10.0, color="grey", lw=0.8, ls="--")
    ax2.axhline(-10.0, color="grey", lw=0.8, ls="--")
    ax2.set_xlabel("time (orbits)")
    ax1.legend(fontsize=8)
    ax2.text(0.01, 0.03, "a line that stops: the projection's rate passed the tumbling limit", fontsize=7,
             transform=ax2.transAxes)  # fmt: skip
    name = next(iter(traces.values()))["scenario"] if traces else ""
    ax1.set_title(f"energy-switching (continuous), scenario {name!r}: planar model vs 3-D plant")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def render(result: Mapping[str, Any], acc: Mapping[str, Any], meta: Mapping[str, Any]) -> str:
    """The text of sim-to-real.md (every number from ``result`` and ``acc``)."""
    lines = [
        "# Sim-to-real: the planar model vs the 3-D plant",
        "",
        f"Command: `{meta['command']}` ({meta['wall_time_s']:.0f} s wall in all, on {meta['versions']['machine']}; "
        f"commit {meta['versions'].get('git_commit', '?')}).",
        "",
        f"Each policy on the `{meta['scenarios']}` suite ({result['episodes_per_run']} episodes of 400 steps of 30 s, "
        f"2.1 orbits), on `LorentzPendulum-v0` (the planar model the policies are made for) and on "
        "`LorentzDumbbell3D-v0` (the rigid dumbbell in the tilted dipole rotating with the Earth, physical relative "
        f"speed) at four tilts. Episode i resets with seed {meta['seed']} + i, which on the 3-D plant draws the "
        "dipole's longitude; the rod starts in the orbit plane. Success is `agents.scoring.capture_step`'s rule "
        "(captured and held to the end, not tumbled); on the 3-D plant it also needs |β| ≤ 10° (the env's "
        "`out_of_plane_bound`) from the capture step on. The number in brackets is the in-plane rule alone.",
        "",
        *tables(result),
        "",
        "![one episode](sim-to-real-episode.png)",
        "",
        "## Why small tilts matter: the out-of-plane mode of a held target",
        "",
        *mode_lines(meta["mode"]),
        "",
        "## The 3-D integrator's accuracy",
        "",
        *accuracy_lines(acc),
        "",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """``python benchmarks/sim_to_real.py [--scenarios quick] [--seed 0] [--out-dir DIR] [--accuracy-only]``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenarios", default="quick", help="scenario suite name or file (default quick)")
    p.add_argument("--seed", type=int, default=0, help="episode i resets with seed + i (default 0)")
    p.add_argument("--out-dir", default="benchmarks/results", help="output directory")
    p.add_argument("--policies", default=None, help="comma-separated subset of the policies (default all)")
    p.add_argument("--accuracy-only", action="store_true", help="print the integrator's accuracy only")
    args = p.parse_args(argv)
    only = [s for s in args.policies.split(",") if s] if args.policies else None
    try:
        out_dir = check_output_dir(args.out_dir, "--out-dir")
        bad = sorted(set(only or ()) - set(POLICIES))
        if bad:
            raise ValueError(f"--policies: unknown {bad}; known: {list(POLICIES)}")
        if args.seed < 0:
            raise ValueError(f"--seed must be >= 0, got {args.seed}")
        load_scenarios(args.scenarios)
    except (ValueError, OSError) as exc:
        print(f"sim_to_real.py: error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    acc = accuracy()
    if args.accuracy_only:
        print("\n".join([*accuracy_lines(acc), "", *mode_lines(out_of_plane_mode())]))
        return 0
    result = run(args.scenarios, args.seed, only)
    wall = time.perf_counter() - t0
    out_dir.mkdir(parents=True, exist_ok=True)
    meta = {
        "command": "python benchmarks/sim_to_real.py " + " ".join(shlex.quote(a) for a in argv),
        "wall_time_s": wall,
        "versions": versions(),
        "scenarios": scenario_source(args.scenarios),
        "seed": args.seed,
        "mode": out_of_plane_mode(),
    }
    plot_episode(result, out_dir / "sim-to-real-episode.png")
    write_json(out_dir / "sim-to-real.json", {**meta, "accuracy": acc, "plants": [k for k, *_ in PLANTS], **result})
    (out_dir / "sim-to-real.md").write_text(render(result, acc, meta))
    print(render(result, acc, meta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
