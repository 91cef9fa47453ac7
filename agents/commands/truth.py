"""``lorentz-gym truth``: the independent rigid-dumbbell truth models, their report, and the charge table.

Sub-commands: ``planar`` and ``spatial`` integrate one trajectory and write
JSON; ``report`` measures the pitch models against the truth models
(``docs/truth-model.md``); ``charges`` prints the charge-realism table.
Bad input: one line on stderr, exit 2.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
from pathlib import Path
from typing import Any

from agents.commands._common import json_object

HELP = "truth models (planar / 3-D rigid dumbbell, DOP853): trajectories as JSON, the model-error report, charge table"


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--theta", type=float, default=math.pi, help="initial pitch, rad (default pi)")
    p.add_argument("--theta-dot", type=float, default=0.0015, help="initial pitch rate, rad/s (default 0.0015)")
    p.add_argument("--alpha", type=float, default=3.0, help="constant alpha (v0's charge mapping; default 3)")
    p.add_argument("--alphas", default=None, help="comma-separated alpha schedule, one per --dt (instead of --alpha)")
    p.add_argument("--dt", type=float, default=30.0, help="control interval of --alphas, s (default 30)")
    p.add_argument("--eccentricity", type=float, default=0.0, help="orbit eccentricity (perigee radius r0)")
    p.add_argument("--true-anomaly", type=float, default=0.0, help="initial true anomaly, rad")
    p.add_argument("--t-end", type=float, default=None, help="end time, s (default: one orbital period)")
    p.add_argument("--n-points", type=int, default=101, help="number of output times (default 101)")
    p.add_argument(
        "--params",
        default="paper",
        help="'paper' (v_rel = 7112 m/s), 'physical' (SatelliteParams.physical()) or a JSON object of fields",
    )
    p.add_argument("--out", required=True, help="output JSON file")


def add_arguments(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="truth_cmd", metavar="CMD", required=True)
    planar = sub.add_parser("planar", help="planar rigid dumbbell (aligned dipole, equatorial orbit)")
    _common(planar)
    spatial = sub.add_parser("spatial", help="3-D rigid dumbbell in the tilted, rotating dipole (circular default)")
    _common(spatial)
    spatial.add_argument("--dipole-tilt", type=float, default=9.5, help="dipole tilt psi, deg (default 9.5)")
    spatial.add_argument("--dipole-longitude", type=float, default=0.0, help="dipole longitude L at t = 0, rad")
    spatial.add_argument("--out-of-plane", type=float, default=0.0, help="initial out-of-plane angle, rad")
    spatial.add_argument("--out-of-plane-rate", type=float, default=0.0, help="initial out-of-plane rate, rad/s")
    report = sub.add_parser("report", help="measure eq. 20 / the eccentric equation / the 3-D growth against truth")
    report.add_argument("--seed", type=int, default=0, help="seed of the random states (default 0)")
    report.add_argument("--n-random", type=int, default=20, help="random states per eccentricity (default 20)")
    report.add_argument("--out", default=None, help="also write the numbers as JSON to this file")
    charges = sub.add_parser("charges", help="print the charge-realism table (markdown)")
    charges.add_argument("--alphas", default="0.01,0.03,0.1,0.3,1,3", help="comma-separated alphas")
    charges.add_argument("--radius", type=float, default=0.5, help="sphere radius, m (default 0.5)")
    charges.add_argument("--switch-time", type=float, default=30.0, help="switching time, s (default 30)")


def _params(text: str) -> Any:
    from lorentz_gym.physics import SatelliteParams

    if text == "paper":
        return SatelliteParams()
    if text == "physical":
        return SatelliteParams.physical()
    fields = json_object(text, "--params", "'paper', 'physical' or a JSON object")
    try:
        return SatelliteParams(**fields)
    except TypeError as exc:
        raise ValueError(f"--params: {exc}") from exc


def _alphas(text: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError as exc:
        raise ValueError(f"--alphas must be comma-separated numbers, got {text!r}") from exc
    if not values:
        raise ValueError("--alphas must list at least one alpha")
    return values


def _trajectory(args: argparse.Namespace) -> dict[str, Any]:
    import numpy as np

    params = _params(args.params)
    t_end = params.orbital_period if args.t_end is None else args.t_end
    if not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"--t-end must be > 0 s, got {args.t_end!r}")
    if args.n_points < 2:
        raise ValueError(f"--n-points must be >= 2, got {args.n_points}")
    t = np.linspace(0.0, t_end, args.n_points)
    alpha: Any = args.alpha if args.alphas is None else _alphas(args.alphas)
    kw = {"dt": args.dt if args.alphas is not None else None, "eccentricity": args.eccentricity}
    kw["true_anomaly0"] = args.true_anomaly
    if args.truth_cmd == "planar":
        from agents.truth_planar import simulate_planar

        res = simulate_planar(params, args.theta, args.theta_dot, t, alpha, **kw)
        extra: dict[str, Any] = {}
    else:
        from agents.truth_spatial import simulate_spatial

        res = simulate_spatial(
            params,
            args.theta,
            args.theta_dot,
            t,
            alpha,
            dipole_tilt=args.dipole_tilt,
            dipole_longitude=args.dipole_longitude,
            out_of_plane0=args.out_of_plane,
            out_of_plane_rate0=args.out_of_plane_rate,
            **kw,
        )
        extra = {"dipole_tilt_deg": args.dipole_tilt, "dipole_longitude": args.dipole_longitude}
    return {
        "model": f"truth-{args.truth_cmd}",
        "command": _command(args),
        "params": {k: getattr(params, k) for k in ("mu", "r0", "v_rel", "a", "B0", "mass", "omega_earth")},
        "initial": {"theta": args.theta, "theta_dot": args.theta_dot},
        "alpha": alpha,
        "dt": kw["dt"],
        "eccentricity": args.eccentricity,
        "true_anomaly0": args.true_anomaly,
        **extra,
        "units": {"t": "s", "theta": "rad", "theta_dot": "rad/s", "energy": "J/kg", "angular_momentum": "m^2/s"},
        "result": res.to_dict(),
    }


def _command(args: argparse.Namespace) -> str:
    """The command line that regenerates a trajectory file (from the parsed arguments)."""
    flags = ["theta", "theta_dot", "alpha", "alphas", "dt", "eccentricity", "true_anomaly", "t_end", "n_points"]
    flags += ["params", "dipole_tilt", "dipole_longitude", "out_of_plane", "out_of_plane_rate", "out"]
    parts = ["lorentz-gym", "truth", args.truth_cmd]
    for name in flags:
        value = getattr(args, name, None)
        if value is not None:
            parts += ["--" + name.replace("_", "-"), repr(value) if isinstance(value, float) else str(value)]
    return " ".join(shlex.quote(x) for x in parts)


def _write(path: str, data: dict[str, Any]) -> None:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")


def run(args: argparse.Namespace) -> int:
    try:
        if args.truth_cmd in ("planar", "spatial"):
            data = _trajectory(args)
            _write(args.out, data)
            r = data["result"]
            print(f"wrote {len(r['t'])} samples to {args.out}: theta(t_end) = {r['theta'][-1]:.6f} rad")
        elif args.truth_cmd == "report":
            from agents.truth_report import format_report, measure

            if args.n_random < 1:
                raise ValueError(f"--n-random must be >= 1, got {args.n_random}")
            m = measure(seed=args.seed, n_random=args.n_random)
            print(format_report(m))
            if args.out:
                _write(args.out, m)
        else:
            from lorentz_gym import charge

            print(format_charge_table_for(args, charge))
    except ValueError as exc:
        print(f"lorentz-gym truth {args.truth_cmd}: {exc}", file=sys.stderr)
        return 2
    return 0


def format_charge_table_for(args: argparse.Namespace, charge: Any) -> str:
    """The charge table for the ``charges`` sub-command's arguments."""
    return charge.format_charge_table(charge.charge_table(_alphas(args.alphas), args.radius, args.switch_time))
