"""Command line: ``phantom-cosim build`` and ``phantom-cosim run``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .build import DEFAULT_BUILD_DIR, BuildError, build_all


def _parameter(text: str) -> tuple[str, str]:
    key, separator, value = text.partition("=")
    component, dot, variable = key.strip().partition(".")
    if not separator or not dot or not component or not variable or not value.strip():
        raise argparse.ArgumentTypeError(
            f"{text!r} is not COMPONENT.VARIABLE=VALUE (for example controller.Kp[3]=40)")
    return key.strip(), value.strip()


def _positive(unit: str):
    def convert(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number ({unit})") from None
        if not 0.0 < value < float("inf"):
            raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0 {unit}")
        return value
    return convert


def _build(args: argparse.Namespace) -> int:
    print(build_all(args.build_dir))
    return 0


def _run(args: argparse.Namespace) -> int:
    from .master import ParameterValueError, SimulationError, load_system, resolve_parameters, run_system
    from .metrics import compute_metrics, summary_table
    from .plots import write_plots
    from .scenario import ScenarioError, check_task, parse_waypoints, task_of, waypoint_parameters

    ssp = args.ssp if args.ssp is not None else build_all(args.build_dir, force=False)
    overrides = dict(args.param)
    out_dir = args.out
    with load_system(ssp) as system:
        try:
            values = resolve_parameters(system, overrides)
            if args.waypoints is not None or args.speed is not None:
                waypoints, speed, l1, l2, limits = task_of(system, values)
                if args.waypoints is not None:
                    waypoints = parse_waypoints(args.waypoints)
                if args.speed is not None:
                    speed = args.speed
                overrides = waypoint_parameters(waypoints, speed, l1, l2, limits) | overrides
                values = resolve_parameters(system, overrides)
            check_task(system, values)
        except (ParameterValueError, ScenarioError) as error:
            args.parser.error(str(error))
        out_dir.mkdir(parents=True, exist_ok=True)
        progress = _progress_printer(args.stop_time or system.stop_time) if sys.stderr.isatty() else None
        failure = None
        try:
            result = run_system(system, values, stop_time=args.stop_time, step=args.step,
                                progress=progress)
        except SimulationError as error:
            failure, result = error, error.result
    result.write_csv(out_dir / "results.csv")
    metrics = compute_metrics(result)
    metrics["ssp"] = str(ssp)
    metrics["step_s"] = result.step
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if len(result.time):
        write_plots(result, out_dir)
    for message in result.log:
        print(f"warning: {message}", file=sys.stderr)
    print(summary_table(metrics))
    print(f"results in {out_dir}/: results.csv, metrics.json, force.png, tip_position.png, "
          "joint_angles.png, tracking_error.png")
    if failure is not None:
        print(f"phantom-cosim: error: {failure}", file=sys.stderr)
        return 1
    return 0


def _progress_printer(stop_time: float):
    last = [-1]

    def report(t: float) -> None:
        percent = int(100 * t / stop_time) if stop_time > 0 else 100
        if percent // 10 != last[0]:
            last[0] = percent // 10
            print(f"\rsimulating: {percent:3d} % (t = {t:.3f} s)", end="" if percent < 100 else "\n",
                  file=sys.stderr, flush=True)

    return report


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="phantom-cosim",
        description="Co-simulation of the PHANToM haptic interface with FMI 2.0 FMUs and SSP.")
    commands = parser.add_subparsers(dest="command", required=True)

    build = commands.add_parser("build", help="build the three FMUs and the .ssp into the build folder")
    build.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR,
                       help="output folder (default: %(default)s)")
    build.set_defaults(handler=_build)

    run = commands.add_parser(
        "run", help="simulate the .ssp with the Gauss-Seidel master; write results, metrics, plots")
    run.add_argument("--ssp", type=Path, help="system to run (default: build it if missing)")
    run.add_argument("--out", type=Path, default=Path("results"),
                     help="output folder (default: %(default)s)")
    run.add_argument("--stop-time", type=_positive("s"), help="stop time (s), default from the SSD")
    run.add_argument("--step", type=_positive("s"), help="communication step (s), default from the SSD")
    run.add_argument("--param", type=_parameter, action="append", default=[],
                     metavar="COMPONENT.VARIABLE=VALUE", help="override a parameter (repeatable)")
    run.add_argument("--waypoints", metavar='"x,y,z; x,y,z; ..."',
                     help="task waypoints (m); the plant starts at rest on the first one")
    run.add_argument("--speed", type=_positive("m/s"), metavar="V", help="tip speed along the path (m/s)")
    run.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR,
                     help="where FMUs and the .ssp are built (default: %(default)s)")
    run.set_defaults(handler=_run, parser=run)
    return parser


def main(argv: list[str] | None = None) -> int:
    from .master import SystemDescriptionError

    args = make_parser().parse_args(argv)
    try:
        return args.handler(args)
    except (BuildError, SystemDescriptionError) as error:
        print(f"phantom-cosim: error: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
