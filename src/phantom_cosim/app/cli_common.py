"""What the commands of the command line share: messages, the output folder's check, the .ssp."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from ..fmu.build import build_all


def to_stderr(text: str) -> None:
    print(f"phantom-cosim: {text}", file=sys.stderr)


def check_out(args, files: tuple[str, ...] = ()) -> None:
    """Refuse an unusable --out before anything runs (exit 2), and one where a folder stands in
    the place of one of the ``files`` the command writes; creates nothing."""
    from ..outputs import OutputError, check_folder

    try:
        check_folder(args.out)
    except OutputError as error:
        args.parser.error(str(error))
    folders = [name for name in files if (args.out / name).is_dir()]
    if folders:
        verb = "is a folder" if len(folders) == 1 else "are folders"
        args.parser.error(f"--out {args.out}: {', '.join(folders)} there {verb} where this command writes a file: "
                          "remove it or give another --out")


def resume_command_of(args) -> str:
    """This command line, shell-quoted, with --resume: what continues a stopped sweep or tuning."""
    return shlex.join(["phantom-cosim", *sys.argv[1:]] + ([] if args.resume else ["--resume"]))


def ssp_of(args) -> Path:
    """The --ssp given (refused with exit 2 when it names no file), else the one built from
    this project's sources when missing or older than them."""
    if args.ssp is None:
        return build_all(args.build_dir, force=False, notify=to_stderr)
    if args.ssp.is_dir():
        args.parser.error(f"--ssp {args.ssp} is a folder, not an .ssp file")
    if not args.ssp.is_file():
        args.parser.error(f"--ssp {args.ssp}: no such .ssp file")
    from ..master.ssp.archive import read_description
    from ..master.ssp.model import SystemDescriptionError

    try:
        read_description(args.ssp)  # an FMU or another zip given for the system is a usage error
    except SystemDescriptionError as error:
        args.parser.error(f"--ssp {args.ssp}: {error}")
    return args.ssp


def replacement_warnings(system, fmus: dict, given) -> list[str]:
    """For each replaced component, the parameters the system's parameter sets bind to other
    values than the newcomer's own start values (what it runs with), unless ``given`` (the
    command's --param, --vary or searched names) sets them."""
    warnings = []
    for name, path in fmus.items():
        overridden = [f"{name}.{parameter}" for parameter in system.components[name].bound_over_starts()
                      if f"{name}.{parameter}" not in given]
        if overridden:
            warnings.append(f"the system's parameter sets give {', '.join(overridden)} other values than "
                            f"{Path(path).name}'s own start values, and those are what it runs with (--param "
                            "sets others)")
    return warnings


def replaced_ssp_of(args, given=()) -> Path:
    """ssp_of(args) with the --fmu replacements packed in (into the cache, named by content), so
    that every run of a sweep or tuning, on any worker, gets the same whole .ssp; a misfit is
    refused (exit 2). Warns of the parameters the system binds over a newcomer's own values,
    unless ``given`` names them."""
    ssp = ssp_of(args)
    if not args.fmu:
        return ssp
    from ..cache import cache_root, file_digest
    from ..master.ssp import ReplacementError, load_system, write_with_replacements

    fmus = dict(args.fmu)
    replacing = [f"{name}{file_digest(Path(path))[:16]}" for name, path in sorted(fmus.items()) if Path(path).is_file()]
    key = "-".join([file_digest(ssp)[:16], *replacing])
    target = cache_root() / "replaced" / f"{ssp.stem}-{key}.ssp"
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        replaced = write_with_replacements(ssp, fmus, target)
    except ReplacementError as error:
        args.parser.error(str(error))
    with load_system(replaced) as system:
        for warning in replacement_warnings(system, fmus, set(given)):
            to_stderr(f"warning: {warning}")
    return replaced


def positive(unit: str):
    """An argparse type: a finite number > 0 in ``unit``."""
    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number ({unit})") from None
        if not 0.0 < value < float("inf"):
            raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0 {unit}")
        return value
    return convert


def add_call_timeout(parser, calls: str = "FMI call") -> None:
    """--call-timeout, for a command whose FMUs run in a child process (``calls``: which of their calls)."""
    from ..master.supervised import CALL_TIMEOUT

    parser.add_argument("--call-timeout", type=positive("s"), default=CALL_TIMEOUT, metavar="S",
                        help=f"seconds one {calls} may take before its FMU is taken to hang and stopped "
                             "(default: %(default)g)")
