"""The `check` and `compare` commands: a test bench for one block, and runs side by side."""

from __future__ import annotations

import argparse
from pathlib import Path

from .cli_common import check_out, ssp_of


def _not_an_fmu_file(path: Path) -> str | None:
    """What ``path`` is instead of an FMU file, or None when it is a zip archive."""
    import zipfile

    if not path.exists():
        return "no such file"
    if path.is_dir():
        return "is a folder, not an FMU file"
    if not path.is_file():
        return "is not a regular file (a device, pipe or socket), not an FMU file"
    if not zipfile.is_zipfile(path):
        return "is not an FMU (not a zip archive; empty or truncated?)"
    return None


def check_command(args: argparse.Namespace) -> int:
    from ..outputs import FolderLock, prepare_folder
    from .check import check_lines, guess_role, write_check_report
    from .check_isolated import run_checks_isolated

    problem = _not_an_fmu_file(args.fmu_file)
    if problem:
        args.parser.error(f"{args.fmu_file}: {problem}")
    check_out(args, ("check.json", "check.png"))
    role = args.role
    if role is None:
        try:
            role = guess_role(args.fmu_file)
        except Exception as error:  # not an FMU fmpy can read
            args.parser.error(f"{args.fmu_file} is not an FMU that can be read: {error}")
        if role is None:
            args.parser.error(f"{args.fmu_file}: its connectors fit no single role: give --as planner, controller "
                              "or plant")
    ssp = ssp_of(args)
    with FolderLock(prepare_folder(args.out)):
        checks, loops = run_checks_isolated(args.fmu_file, role, ssp, args.interface_only, args.call_timeout)
        written = write_check_report(checks, loops, args.fmu_file, role, args.out)
    print(f"{args.fmu_file} as the {role} of {ssp}:")
    print(check_lines(checks))
    failed = [c for c in checks if c.status == "fail"]
    print(f"{len(checks) - len(failed)} of {len(checks)} checks passed or reported; "
          f"written: {', '.join(str(path) for path in written)}")
    return 1 if failed else 0


def compare_command(args: argparse.Namespace) -> int:
    from .compare import CompareError, compare_runs

    if len(args.runs) < 2:
        args.parser.error("give two or more run folders to compare")
    check_out(args, ("compare.json", "compare.png"))
    try:
        table, written = compare_runs(args.runs, args.out, args.any_task)
    except CompareError as error:
        args.parser.error(str(error))
    print(table)
    print(f"written: {', '.join(str(path) for path in written)}")
    return 0
