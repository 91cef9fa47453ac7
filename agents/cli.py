"""The ``lorentz-gym`` command line.

Each verb lives in its own module under :mod:`agents.commands` exposing
``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``; the
module is imported only when its verb runs, so ``lorentz-gym --help`` stays fast.

Two entry points: :func:`console` (the ``lorentz-gym`` script) turns a user error (``ValueError``,
``OSError``, e.g. a bad ``--env-kwargs`` key, a missing or non-UTF-8 scenario file, an unwritable
``--out``) into one line ``lorentz-gym <verb>: error: ...`` on stderr and exit status 2, with no
traceback (``--debug``, anywhere on the line, shows it); Ctrl-C exits 130. :func:`main` runs a
command line in-process and lets those exceptions through (for tests and scripts).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: verb -> module that implements it
VERBS: dict[str, str] = {
    "reproduce": "agents.commands.reproduce",
    "train": "agents.commands.train",
    "evaluate": "agents.commands.evaluate",
    "scenarios": "agents.commands.scenarios",
    "benchmark": "agents.commands.benchmark",
    "truth": "agents.commands.truth",
    "tune": "agents.commands.tune",
    "sweep": "agents.commands.sweep",
}

#: exit status of a user error (argparse's)
USAGE_ERROR = 2


def _available() -> dict[str, object]:
    mods = {}
    for verb, name in VERBS.items():
        try:
            mods[verb] = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:  # a real missing dependency inside the module: surface it
                raise
    return mods


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lorentz-gym",
        description="Lorentz-force attitude control of a charged pendulum satellite: env, agents, benchmarks.",
        epilog="--debug (anywhere on the line): show the traceback of an error instead of one line.",
    )
    sub = parser.add_subparsers(dest="verb", metavar="VERB")
    for verb, mod in _available().items():
        p = sub.add_parser(verb, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run a command line in-process; errors propagate as exceptions (see :func:`console`)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.verb is None:
        parser.print_help()
        return 0
    return int(args._run(args) or 0)


def _verb(argv: Sequence[str]) -> str | None:
    return next((a for a in argv if a in VERBS), None)


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) not in str(exc.args):
        return f"{exc.strerror or exc}: {exc.filename}"
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text


def console(argv: Sequence[str] | None = None) -> int:
    """The ``lorentz-gym`` script: :func:`main`, with user errors as one line and exit status 2."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    prog = " ".join(filter(None, ("lorentz-gym", _verb(argv))))
    try:
        return main(argv)
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:
        if debug:
            raise
        print(f"{prog}: error: {_one_line(exc)} (--debug for the traceback)", file=sys.stderr)
        return USAGE_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console())
