"""The ``bayesjump`` entry point."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from bayesjump import __version__
from bayesjump.errors import BayesJumpError

# Subcommand modules, in the order `bayesjump --help` lists them.
SUBCOMMANDS = (
    "demo",
    "analyze",
    "track",
    "fit",
    "batch",
    "simulate",
    "design",
    "agree",
    "reference",
    "report",
)

DESCRIPTION = """\
Measure vertical jump height from one video of the jump.

bayesjump tracks a point near the centre of mass (an ArUco marker on the sacrum, or the
face), fits the free-fall parabola of each jump and uses known gravity to turn pixels
into metres: the jump calibrates itself (Webering et al.). The Bayesian fit adds honest
credible intervals and flags jumps that should be redone.
"""

EPILOG = """\
examples:
  bayesjump demo                          render, track and analyse a built-in example
  bayesjump analyze trial.csv -o jumps.csv
  bayesjump track clip.mp4 -o trial.csv --overlay annotated.mp4
  bayesjump simulate --n 20 --seed 1 -o sim/
  bayesjump fit sim/manifest.csv -o fit/
  bayesjump design --vary distance_m=1.5,2.5,3.5 -o design/
  bayesjump batch study/manifest.csv -o results/ --fit map

Run `bayesjump COMMAND --help` for the options of each command.
"""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bayesjump",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"bayesjump {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"bayesjump.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):  # no command: say what there is, and fail
        parser.print_help(sys.stderr)
        return 2
    try:
        from bayesjump.cli._common import check_outputs

        check_outputs(args)  # an unwritable output fails now, not after the work
        return int(args.handler(args) or 0)
    except BayesJumpError as exc:
        print(f"bayesjump {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"bayesjump {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # `bayesjump ... | head`: stdout closed early is not an error.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
