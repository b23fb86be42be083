"""The `check` and `compare` commands: a test bench for one block, and runs side by side."""

from __future__ import annotations

import argparse

from .cli_common import check_out, ssp_of


def check_command(args: argparse.Namespace) -> int:
    from .check import check_lines, guess_role, run_checks, write_check_report

    if not args.fmu_file.is_file():
        args.parser.error(f"{args.fmu_file}: no such FMU file")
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
    checks, loops = run_checks(args.fmu_file, role, ssp, args.interface_only)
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
