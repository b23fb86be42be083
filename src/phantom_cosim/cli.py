"""Command line: ``phantom-cosim build``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .build import DEFAULT_BUILD_DIR, BuildError, build_fmus


def _build(args: argparse.Namespace) -> int:
    for component, path in build_fmus(args.build_dir).items():
        print(f"{component:<10} {path}")
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="phantom-cosim",
        description="Co-simulation of the PHANToM haptic interface with FMI 2.0 FMUs and SSP.")
    commands = parser.add_subparsers(dest="command", required=True)
    build = commands.add_parser("build", help="build the three FMUs into the build folder")
    build.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR,
                       help="output folder (default: %(default)s)")
    build.set_defaults(handler=_build)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    try:
        return args.handler(args)
    except BuildError as error:
        print(f"phantom-cosim: error: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
