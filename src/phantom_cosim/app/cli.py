"""Command line: the parser of every command, ``build`` and the entry point (the other commands: ``cli_*.py``)."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from ..cache import unusable_root
from ..fmu.build import (
    DEFAULT_BUILD_DIR,
    SSP_NAME,
    SSP_NAMES,
    BuildError,
    build_all,
    platforms_summary,
    up_to_date,
)
from ..fmu.platforms import ALL, HOW_TO_GET, ZIG_FIRST_USE, PlatformError, selected_platforms
from ..master.results import SimulationInterrupted
from ..master.stopping import SIGNALS
from .cli_blocks import check_command, compare_command
from .cli_common import add_call_timeout, to_stderr
from .cli_common import positive as _positive
from .cli_run import run_command
from .cli_sweeps import sweep_command, tune_command
from .local_cluster import local_cores
from .runs import STALL_TIMEOUT


def _parameter(text: str) -> tuple[str, str]:
    key, separator, value = text.partition("=")
    component, dot, variable = key.strip().partition(".")
    if not separator or not dot or not component or not variable or not value.strip():
        raise argparse.ArgumentTypeError(
            f"{text!r} is not COMPONENT.VARIABLE=VALUE (for example controller.Kp[3]=40)")
    return key.strip(), value.strip()


def _at_least(lowest: int, what: str, highest: int | None = None):
    def convert(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of {what}") from None
        if value < lowest or (highest is not None and value > highest):
            allowed = f"at least {lowest}" if highest is None else f"{lowest} to {highest}"
            raise argparse.ArgumentTypeError(f"{value} {what}: give {allowed}")
        return value
    return convert


def _replacement(text: str) -> tuple[str, Path]:
    component, separator, path = text.partition("=")
    if not separator or not component or not path:
        raise argparse.ArgumentTypeError(f"{text!r}: expected COMPONENT=PATH (e.g. controller=MyPid.fmu)")
    return component, Path(path)


class _Replacements(argparse.Action):
    """--fmu, repeatable: the (component, path) pairs in their order; a component given twice is
    refused, as the last would silently win."""

    def __call__(self, parser, namespace, value, option_string=None):
        given = dict(getattr(namespace, self.dest))
        component, path = value
        if component in given:
            parser.error(f"--fmu: component {component} given twice ({given[component]}, then {path}): "
                         "give one FMU per component")
        setattr(namespace, self.dest, [*given.items(), value])


def _platforms(text: str) -> list[str]:
    """--platforms: comma-separated platform names or ``all``, each one this machine can build."""
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise argparse.ArgumentTypeError(f"{text!r}: give {', '.join(HOW_TO_GET)} or {ALL}, comma-separated")
    try:
        return [p.name for p in selected_platforms(names)]
    except PlatformError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _build(args: argparse.Namespace) -> int:
    if not args.force and up_to_date(args.build_dir, args.platforms):
        to_stderr(f"{args.build_dir} is up to date: nothing it is built from has changed (--force rebuilds)")
        for line in platforms_summary(args.build_dir):
            to_stderr(line)
        ssp = args.build_dir / SSP_NAME
    else:
        ssp = build_all(args.build_dir, notify=to_stderr, platforms=args.platforms)
    for name in SSP_NAMES:
        print(ssp.with_name(name))
    return 0


def _scheduler_address(text: str) -> str:
    """A Dask scheduler address, checked as Dask reads it (scheme://host:port)."""
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    try:
        scheme, location = parse_address(text)
        get_backend(scheme)  # one of Dask's (http:// is a dashboard's)
        if scheme in ("tcp", "tls", "ws", "wss", "ucx"):
            parse_host_port(location)
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"{text!r} is not a Dask scheduler address (expected tcp://HOST:PORT): "
                                         f"{error}") from None
    return text


BUILD_DIR_HELP = "where FMUs and the .ssp are built (default: build/ in the source checkout)"


def _command(commands, name: str, summary: str, description: str, examples: str):
    return commands.add_parser(name, help=summary, description=f"{summary}.\n\n{description}",
                               epilog="examples:\n" + examples, formatter_class=argparse.RawDescriptionHelpFormatter)


def make_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="phantom-cosim",
        description="Co-simulation of the PHANToM haptic interface with FMI 2.0 and 3.0 FMUs and SSP.")
    parser.add_argument("--version", action="version", version=f"phantom-cosim {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    build = _command(commands, "build", "build the three FMUs and the .ssp into the build folder",
                     "Builds PhantomPlant.fmu, CartesianPid.fmu and LinePlanner.fmu in both flavours (pythonfmu\n"
                     "in fmus/, Python-free in native/) and their FMI 3.0 twins (fmi3/), and packs each set\n"
                     "with ssp/ into PhantomCosim.ssp, PhantomCosimNative.ssp and PhantomCosimFmi3.ssp.\n"
                     "Every FMU carries binaries for this machine's platform and the others asked for with\n"
                     "--platforms (a rebuild keeps them); the build says what they carry and what they lack.",
                     "  phantom-cosim build\n  phantom-cosim build --platforms all\n"
                     "  phantom-cosim build --platforms linux64,win64 --build-dir /tmp/fmus")
    build.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR, help=BUILD_DIR_HELP)
    build.add_argument("--force", action="store_true",
                       help="build even when nothing the build folder was built from has changed")
    build.add_argument("--platforms", type=_platforms, metavar="LIST",
                       help=f"the platforms the FMUs carry binaries for: comma-separated {', '.join(HOW_TO_GET)}, "
                            f"or {ALL} (every one this machine can build); default: this machine's, and those the "
                            f"build folder's FMUs carry already (win64: {ZIG_FIRST_USE['win64']})")
    build.set_defaults(handler=_build)

    run = _command(
        commands, "run", "simulate the .ssp with the Gauss-Seidel master; write results, metrics, plots",
        "Writes results.csv (every output at every step, streamed), metrics.json and the report's\n"
        "figures to --out. Without --stop-time the run lasts until 1 s after the trajectory's end.\n"
        "Exit status: 0 done, 1 a component failed (rows kept), 2 bad arguments, 128+n on signal n.",
        "  phantom-cosim run\n"
        "  phantom-cosim run --param controller.gravity_compensation=true --out gc\n"
        "  phantom-cosim run --waypoints \"-0.03,0,0.04; 0.03,0.02,0.05\" --speed 0.05\n"
        "  phantom-cosim run --stop-time 600 --output-interval 0.01 --real-time\n"
        "  phantom-cosim run --fmu controller=MyPid.fmu --out mine")
    run.add_argument("--ssp", type=Path, help="system to run (default: build it if missing)")
    _add_fmu(run)
    run.add_argument("--out", type=Path, default=Path("results"),
                     help="output folder (default: %(default)s)")
    run.add_argument("--stop-time", type=_positive("s"),
                     help="stop time (s); default: 1 s after the trajectory's end (the SSD's for other systems)")
    run.add_argument("--step", type=_positive("s"), help="communication step (s), default from the SSD")
    run.add_argument("--param", type=_parameter, action="append", default=[],
                     metavar="COMPONENT.VARIABLE=VALUE", help="override a parameter (repeatable)")
    run.add_argument("--waypoints", metavar='"x,y,z; x,y,z; ..."',
                     help="task waypoints (m); the plant starts at rest on the first one")
    run.add_argument("--speed", type=_positive("m/s"), metavar="V", help="tip speed along the path (m/s)")
    run.add_argument("--animate", action="store_true", help="also write arm.gif, the arm following its task")
    run.add_argument("--fail-on-limits", action="store_true",
                     help="exit with code 3 (after writing every result) when a joint torque exceeded its limit or "
                          "the joints left their limits, for scripts and CI; without it such a run exits 0 with "
                          "the warning")
    run.add_argument("--output-interval", type=_positive("s"), metavar="S",
                     help="record every S seconds, a whole number of steps (default: every step)")
    run.add_argument("--real-time", type=_positive("x real time"), nargs="?", const=1.0, metavar="FACTOR",
                     help="pace the steps to the wall clock at FACTOR (0.001 to 1000) times real time (default 1); "
                          "deadline statistics go to metrics.json and the summary")
    run.add_argument("--model-exchange", action="append", default=[], metavar="COMPONENT",
                     help="run this component through its FMU's Model Exchange interface, integrated by the master "
                          "with CVode between communication points (repeatable; an FMU that offers only Model "
                          "Exchange runs so anyway, and so does a component the SSD annotates pc:ModelExchange)")
    run.add_argument("--tolerance", type=_positive("(relative)"), metavar="RTOL",
                     help="relative tolerance of every Model Exchange integration (default: the SSD annotation's, "
                          "else the FMU's DefaultExperiment tolerance, else 1e-6)")
    add_call_timeout(run, "FMI call of a run with --fmu (its FMUs run in a child process)")
    run.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR, help=BUILD_DIR_HELP)
    run.set_defaults(handler=run_command, parser=run)

    sweep = _command(
        commands, "sweep", "run a grid or a random sample over parameters",
        "Each run adds a row of metrics to --out/sweep.csv as it finishes; --resume runs the missing\n"
        "ones. Runs go to Dask workers on this machine (--workers) or to a --scheduler.",
        '  phantom-cosim sweep --vary "controller.Kp[3]=20:80:4" --vary "plant.ma=+-20%:3"\n'
        '  phantom-cosim sweep --vary "plant.l1=0.20:0.23" --random 50 --seed 1 --out sweep-l1')
    sweep.add_argument("--vary", action="append", required=True, metavar="COMPONENT.VARIABLE=SPEC",
                       help="values a,b,c; range low:high[:count]; or +-P%%[:count] of the default "
                            "(count 5 by default); repeat for a grid")
    sweep.add_argument("--random", type=int, metavar="N", help="N random draws instead of the grid")
    sweep.add_argument("--seed", type=_at_least(0, "as a seed"), default=0, help="seed of the random draws (default 0)")
    sweep.add_argument("--out", type=Path, default=Path("sweep"), help="output folder (default: %(default)s)")
    sweep.add_argument("--resume", action="store_true", help="skip the runs already in --out/sweep.csv")
    _add_common(sweep)
    sweep.set_defaults(handler=sweep_command, parser=sweep)

    tune = _command(
        commands, "tune", "search the PID gains (scipy.optimize) on trajectories",
        "Nelder-Mead on the logarithm of the nine gains; writes tune.json and two plots to --out.\n"
        "Each evaluation goes to --out/tune_evaluations.jsonl as it finishes: a stopped search\n"
        "continues with --resume, to the result an uninterrupted one gives.",
        "  phantom-cosim tune\n  phantom-cosim tune --max-evaluations 50 --workers 0\n"
        "  phantom-cosim tune --method cmaes --population 16 --seed 3 --ssp build/PhantomCosimNative.ssp\n"
        '  phantom-cosim tune --vary "plant.ma=+-20%:3" --vary "plant.mc=+-20%:3" --workers 2')
    tune.add_argument("--trajectory", action="append", default=[], metavar='"x,y,z; ..."',
                      help="a tuning trajectory (repeatable; default: three built-in ones)")
    tune.add_argument("--validate", metavar='"x,y,z; ..."', help="held-out trajectory (default: built-in)")
    tune.add_argument("--speed", type=_positive("m/s"), default=0.1, help="tip speed (default %(default)s m/s)")
    tune.add_argument("--max-evaluations", type=int, default=150, help="cost evaluations (default %(default)s)")
    tune.add_argument("--method", choices=("nelder-mead", "cmaes"), default="nelder-mead",
                      help="nelder-mead (one point at a time, the default) or cmaes (a population a "
                           "generation, evaluated at once on the workers)")
    tune.add_argument("--population", type=_at_least(2, "candidates"), metavar="N",
                      help="cmaes: candidates a generation (default: 10, or one per worker if more)")
    tune.add_argument("--seed", type=_at_least(1, "as a seed", 2**32 - 1),  # CMA-ES's (numpy's legacy) seeds
                      help="cmaes: seed (default 1)")
    tune.add_argument("--vary", action="append", default=[], metavar="COMPONENT.VARIABLE=SPEC",
                      help="robust tuning: average the cost over these cases too, as sweep --vary declares "
                           "them (e.g. plant.ma=+-20%%:3; repeat for a grid)")
    tune.add_argument("--out", type=Path, default=Path("tune"), help="output folder (default: %(default)s)")
    tune.add_argument("--resume", action="store_true",
                      help="continue the search whose evaluations are in --out/tune_evaluations.jsonl")
    _add_common(tune, stop_time=False)
    tune.set_defaults(handler=tune_command, parser=tune)

    check = _command(
        commands, "check", "test one FMU standing in for the planner, the controller or the plant",
        "FMI checks (validation, life cycle, state, forbidden sets), the fit to the system, the role's\n"
        "cross-check reference and the closed loop with the two reference blocks on the default and\n"
        "a held-out task. Writes check.json and check.png. Exit status: 0 every check passed, 1 one\n"
        "failed, 2 bad arguments.",
        "  phantom-cosim check build/native/CartesianPid.fmu\n"
        "  phantom-cosim check MyPid.fmu --as controller --interface-only --out check-mypid")
    check.add_argument("fmu_file", type=Path, metavar="FMU", help="the FMU to check")
    check.add_argument("--as", dest="role", choices=("planner", "controller", "plant"),
                       help="the role it stands in for (default: the one whose connectors it has)")
    check.add_argument("--interface-only", action="store_true",
                       help="a block with its own behaviour: report the reference comparison, do not judge it")
    check.add_argument("--ssp", type=Path, help="the system to check it in (default: build it if missing)")
    check.add_argument("--out", type=Path, default=Path("check"), help="output folder (default: %(default)s)")
    add_call_timeout(check)
    check.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR, help=BUILD_DIR_HELP)
    check.set_defaults(handler=check_command, parser=check)

    compare = _command(
        commands, "compare", "compare run folders: metrics in one table, tip, error and torque overlaid",
        "Reads metrics.json and results.csv of each folder written by `run`; runs of different tasks\n"
        "(desired paths) are refused unless --any-task. Writes compare.json and compare.png.",
        "  phantom-cosim run --out base && phantom-cosim run --param controller.gravity_compensation=true "
        "--out gc\n  phantom-cosim compare base gc")
    compare.add_argument("runs", type=Path, nargs="+", metavar="RUN", help="result folders (two or more)")
    compare.add_argument("--any-task", action="store_true", help="compare runs of different tasks too")
    compare.add_argument("--out", type=Path, default=Path("compare"), help="output folder (default: %(default)s)")
    compare.set_defaults(handler=compare_command, parser=compare)
    return parser


def _add_fmu(parser) -> None:
    parser.add_argument("--fmu", action=_Replacements, type=_replacement, default=[], metavar="COMPONENT=PATH",
                        help="run with this FMU in the place of the component's (repeatable); it is checked "
                             "against the connections and parameter bindings it must serve")


def _add_common(parser, stop_time: bool = True) -> None:
    parser.add_argument("--ssp", type=Path, help="system to run (default: build it if missing)")
    _add_fmu(parser)
    if stop_time:
        parser.add_argument("--stop-time", type=_positive("s"), help="stop time (s), default from the SSD")
    parser.add_argument("--step", type=_positive("s"), help="communication step (s), default from the SSD")
    parser.add_argument("--workers", type=_at_least(0, "workers"), default=local_cores(),
                        help="Dask worker processes on this machine, at most one per core (default: one per "
                             "core; 0 runs serially in this process)")
    parser.add_argument("--batch", type=_at_least(1, "runs per task"), metavar="N",
                        help="runs per Dask task (default: from the first runs' times, tasks of about 0.1 s, "
                             "so that runs of milliseconds do not spend their time in scheduling)")
    parser.add_argument("--scheduler", metavar="ADDRESS", type=_scheduler_address,
                        help="send the runs to this Dask scheduler instead (tcp://HOST:PORT)")
    parser.add_argument("--stall-timeout", type=_positive("s"), default=STALL_TIMEOUT, metavar="S",
                        help="on Dask, stop (finished runs kept) when no run has finished for S seconds: workers "
                             "stopped, hung or gone (default %(default)g)")
    parser.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR, help=BUILD_DIR_HELP)


def main(argv: list[str] | None = None) -> int:
    from ..fmu.reproducible import SourceDateEpochError
    from ..master.ssp import SystemDescriptionError
    from ..outputs import FolderInUse, OutputError
    from .runs import ClusterStartFailed, SchedulerUnreachable

    # Past a file-size limit a write then fails with a message instead of killing the process.
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    parser = make_parser()
    args = parser.parse_args(argv)
    unusable = unusable_root()
    if unusable is not None:  # every command unpacks or builds into it
        parser.error(unusable)
    try:
        # One set of handlers for the whole command: a signal stops a running execution at its
        # next step boundary, or interrupts at once when none runs.
        with SIGNALS.on_signals():
            try:
                status = args.handler(args)
            except (KeyboardInterrupt, SimulationInterrupted):
                print("\nphantom-cosim: interrupted", file=sys.stderr)
                return 128 + (SIGNALS.signum or signal.SIGINT)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return status
    except BrokenPipeError:
        # The reader went away (run | head): say nothing more, as other tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except (FolderInUse, SourceDateEpochError) as error:
        print(f"phantom-cosim: error: {error}", file=sys.stderr)
        return 2
    except (BuildError, SystemDescriptionError, OutputError, SchedulerUnreachable, ClusterStartFailed) as error:
        print(f"phantom-cosim: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # a second signal while the first was being handled
        print("\nphantom-cosim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
