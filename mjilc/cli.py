"""The `mjilc` command: argument parsing only; every subcommand calls the library.

Bad input (arguments, files, values) ends in one line on stderr, `mjilc: error: ...`, and exit status 2;
`--debug` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence

from .errors import ConfigError


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (ConfigError), handled like every other bad input."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ConfigError(f"{self.prog}: {message} (see '{self.prog} --help')")


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def _crosscheck(args: argparse.Namespace) -> int:
    from .experiments.crosscheck import format_table, run_crosscheck
    from .params import JointParams

    cases = run_crosscheck(JointParams(), args.timestep)
    print(format_table(cases))
    failed = [c for c in cases if not c.passed]
    print(f"{len(cases) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    from .plants.mujoco import DEFAULT_TIMESTEP

    parser = _Parser(prog="mjilc", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("crosscheck", help="MuJoCo against the exact plant: table of gaps; exit 1 on a failure")
    p.add_argument("--timestep", type=positive_float, default=DEFAULT_TIMESTEP, help="MuJoCo timestep [s]")
    p.set_defaults(func=_crosscheck)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    try:
        args = build_parser().parse_args(argv)
        func: Callable[[argparse.Namespace], int] = args.func
        return func(args)
    except ConfigError as exc:
        if debug:
            raise
        print(f"mjilc: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mjilc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
