"""``lorentz-gym scenarios``: write (or check) a scenario file for ``evaluate`` and ``benchmark``."""

from __future__ import annotations

import argparse
import shlex

from agents.commands._common import MAX_EPISODES, check_count, parse_env_kwargs

HELP = "generate a scenario file (a named suite or N draws from the env's default distribution), or --check one"


def add_arguments(p: argparse.ArgumentParser) -> None:
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument(
        "--suite",
        choices=("standard", "quick"),
        help="a named suite: 'standard' (paper's case + hard cases + 100 draws) or 'quick' (a subset of it)",
    )
    what.add_argument(
        "--n", type=int, help=f"N draws from the env's default start and target distribution (at most {MAX_EPISODES:,})"
    )
    what.add_argument(
        "--check",
        metavar="FILE",
        help="validate FILE (or a shipped suite by name) against the env of --env-kwargs; print a one-line summary",
    )
    p.add_argument("--seed", type=int, default=None, help="seed of the random draws (default: 2012 for suites)")
    p.add_argument("--n-draws", type=int, default=None, help="number of draws in a suite (default 100 / 10)")
    p.add_argument(
        "--env-kwargs", default="{}", help="JSON env kwargs for the draws (e.g. a fixed target), or of --check's env"
    )
    p.add_argument("--prefix", default="draw", help="name prefix of the drawn scenarios (default 'draw')")
    p.add_argument("--out", help="output JSON file (required unless --check)")


def _command(args: argparse.Namespace) -> str:
    """The command line that regenerates this file (from the parsed arguments)."""
    parts = ["lorentz-gym", "scenarios"]
    if args.suite:
        parts += ["--suite", args.suite]
    else:
        parts += ["--n", str(args.n)]
    for flag, value in (("--seed", args.seed), ("--n-draws", args.n_draws)):
        if value is not None:
            parts += [flag, str(value)]
    if args.env_kwargs not in ("{}", ""):
        parts += ["--env-kwargs", args.env_kwargs]
    if args.prefix != "draw":
        parts += ["--prefix", args.prefix]
    parts += ["--out", args.out]
    return " ".join(shlex.quote(p) for p in parts)


def run(args: argparse.Namespace) -> int:
    import lorentz_gym
    from agents import scenarios as sc_mod
    from agents.outputs import check_output_file
    from lorentz_gym.config import EnvConfig

    env_kwargs = parse_env_kwargs(args.env_kwargs)
    if args.check:
        scs = sc_mod.load_scenarios(args.check, max_theta_dot=sc_mod.max_abs_theta_dot(env_kwargs))
        kinds = sorted({s.kind for s in scs if s.kind})
        print(
            f"{sc_mod.scenario_source(args.check)}: {len(scs)} valid scenarios"
            + (f" (kinds: {', '.join(kinds)})" if kinds else "")
        )
        return 0
    if not args.out:
        raise ValueError("--out FILE is required (unless --check)")
    check_output_file(args.out, "--out")
    check_count(args.n, "--n")
    omega0 = EnvConfig.from_kwargs(**env_kwargs).omega0
    if args.suite:
        if env_kwargs:
            raise ValueError("--env-kwargs applies to --n draws only; the named suites use the env's defaults")
        seed = sc_mod.STANDARD_SEED if args.seed is None else args.seed
        kw = {} if args.n_draws is None else {"n_draws": args.n_draws}
        scs = sc_mod.SUITES[args.suite](seed=seed, **kw)
    else:
        seed = 0 if args.seed is None else args.seed
        scs = sc_mod.draw_scenarios(args.n, seed, env_kwargs, prefix=args.prefix)
    meta = {
        "command": _command(args),
        "suite": args.suite,
        "seed": seed,
        "draws": "env.reset(seed=seed) then env.reset() for each further draw (LorentzPendulum-v0 defaults)",
        "env_kwargs": env_kwargs,
        "lorentz_gym_version": lorentz_gym.__version__,
        "units": {"theta": "rad", "theta_dot": "rad/s", "target": "rad", "rate": "theta_dot / omega0"},
    }
    path = sc_mod.save_scenarios(args.out, scs, meta, omega0=omega0)
    print(f"wrote {len(scs)} scenarios to {path}")
    return 0
