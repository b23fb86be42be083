"""The run command of the command line: one run of the system, its results, metrics and plots."""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import time

from ..master.results import SimulationInterrupted
from ..master.stopping import SIGNALS
from .cli_common import check_out, replacement_warnings, ssp_of, to_stderr

# Points kept in memory for the plots of a run: every k-th, whatever its length.
PLOT_POINTS = 20_000
# Size of one results.csv row of the default loop (40 columns at 17 digits), measured: 415 B.
CSV_BYTES_PER_ROW = 420


def run_command(args: argparse.Namespace) -> int:
    from ..master.grid import check_grid, grid_index
    from ..master.observers import CsvRecorder, MemoryRecorder
    from ..master.pacing import check_factor
    from ..master.parameters import ParameterValueError, inputs_at_start
    from ..master.results import SimulationError
    from ..master.run import output_stride, run_system
    from ..master.ssp import ReplacementError, load_system
    from ..outputs import FolderLock, OutputError, existing_ancestor, prepare_folder, write_atomically
    from .metrics import MetricsObserver, summary_table
    from .plots import RUN_FILES, write_arm_animation, write_plots
    from .scenario import ScenarioError, implausible_task, parse_waypoints, stop_time_for, task_values

    out_dir = args.out
    check_out(args, RUN_FILES)
    ssp = ssp_of(args)
    fmus = dict(args.fmu)
    try:
        system = load_system(ssp, fmus, args.model_exchange, args.tolerance)
    except ReplacementError as error:
        args.parser.error(str(error))
    with system:
        step = args.step or system.step
        try:
            waypoints = parse_waypoints(args.waypoints) if args.waypoints is not None else None
            values = task_values(system, dict(args.param), waypoints, args.speed)
            stop = stop_time_for(system, values, args.stop_time, step)
            check_grid(system.start_time, stop, step)
            stride = output_stride(args.output_interval, step)
            if args.real_time is not None:
                check_factor(args.real_time)
        except (ParameterValueError, ScenarioError) as error:
            args.parser.error(str(error))
        for warning in implausible_task(system, values):
            to_stderr(f"warning: {warning}")
        at_start = inputs_at_start(system, values)
        if at_start:
            to_stderr("inputs left at their start values (not connected, bound or given): "
                      + ", ".join(f"{name} = {value!r}" for name, value in at_start.items()))
        for conversion in system.unit_conversions:
            to_stderr(f"converted: {conversion}")
        for warning in replacement_warnings(system, fmus, dict(args.param)):
            to_stderr(f"warning: {warning}")
        # Every k-th point is kept in memory for the plots, whatever the run's length.
        rows = grid_index(system.start_time, stop, step) + 1
        needed = rows / stride * CSV_BYTES_PER_ROW
        free = shutil.disk_usage(existing_ancestor(out_dir)).free
        if needed > free:
            args.parser.error(f"results.csv would need about {needed / 1e9:.3g} GB ({rows // stride} rows) and "
                              f"{out_dir} has {free / 1e9:.3g} GB free; shorten the run or record less often "
                              "with --output-interval")
        plotted = MemoryRecorder(every=stride * max(1, math.ceil(rows / stride / PLOT_POINTS)))
        metrics_observer = MetricsObserver()
        results = CsvRecorder(out_dir / "results.csv", every=stride)
        progress = ProgressLine(stop) if sys.stderr.isatty() else None
        with FolderLock(prepare_folder(out_dir)):
            failure, real_time = None, None
            try:
                real_time = run_system(
                    system, values, stop_time=stop, step=step, progress=progress, real_time=args.real_time,
                    observers=(metrics_observer, plotted, results), keep_rows=False,
                    call_timeout=args.call_timeout if fmus else None).real_time
            except (SimulationError, SimulationInterrupted) as error:
                failure, real_time = error, error.result.real_time
            if progress is not None:
                progress.end_line()
            result = plotted.result(None if failure is None else str(failure))
            if results.restored:
                to_stderr(f"warning: {out_dir} was removed during the run: made again, with results.csv "
                          "from the rows kept")
            if isinstance(failure, SimulationInterrupted):
                to_stderr(f"{failure}: writing the metrics and plots of the rows so far (a second signal "
                          "stops at once, without them)")
            # A signal now waits until the outputs are written, so that each of them is whole.
            with SIGNALS.honoured():
                try:
                    metrics = metrics_observer.metrics(result.error, result.log)
                    # results.csv has every stride-th of the points the metrics saw, from the first,
                    # unless a write failed (a full disk) and cut it.
                    metrics.update(ssp=str(ssp), step_s=step, output_interval_s=stride * step,
                                   results_rows=results.rows_written)
                    if fmus:
                        metrics["fmus"] = {name: str(path) for name, path in fmus.items()}
                    metrics["inputs_at_start"] = at_start
                    integrated = {name: c.tolerance for name, c in system.components.items() if c.integrated}
                    if integrated:  # the components run as Model Exchange, with their tolerances
                        metrics["model_exchange"] = integrated
                    if system.unit_conversions:
                        metrics["unit_conversions"] = system.unit_conversions
                    if real_time is not None:
                        metrics["real_time"] = real_time
                    write_atomically(out_dir / "metrics.json", json.dumps(metrics, indent=2) + "\n")
                    written = ["results.csv", "metrics.json"]
                    if len(result.time) and metrics_observer.unavailable is None:
                        written += [p.name for p in write_plots(result, out_dir)]
                        if args.animate:
                            to_stderr(f"writing {out_dir / 'arm.gif'} (some seconds)")
                            written.append(write_arm_animation(result, out_dir).name)
                    # Files an earlier run wrote and this one did not (an old arm.gif) would pass for
                    # this run's: only the project's own names go, never another file of the user's.
                    stale = [name for name in RUN_FILES if name not in written and (out_dir / name).is_file()]
                    for name in stale:
                        (out_dir / name).unlink()
                    for message in result.log:
                        print(f"warning: {message}", file=sys.stderr)
                    print(summary_table(metrics))
                    print(f"results in {out_dir}/: {', '.join(written)}")
                    if stale:
                        print(f"removed from {out_dir}/ what an earlier run wrote and this one did not: "
                              f"{', '.join(stale)}")
                except OutputError:
                    if failure is not None:  # what stopped the run first (a table cut by a full disk)
                        to_stderr(f"error: {failure}")
                    raise
    if isinstance(failure, SimulationInterrupted):
        print(f"phantom-cosim: {failure}; the rows before are written", file=sys.stderr)
        return 128 + failure.signum
    if failure is not None:
        print(f"phantom-cosim: error: {failure}", file=sys.stderr)
        return 1
    if SIGNALS.signum:
        return 128 + SIGNALS.signum
    exceeded = limits_exceeded(metrics) if args.fail_on_limits else []
    if exceeded:
        print(f"phantom-cosim: error: {'; '.join(exceeded)} (--fail-on-limits; the results are written)",
              file=sys.stderr)
        return LIMITS_EXIT_CODE
    return 0


# The exit code of a run that went through but exceeded a limit under --fail-on-limits.
LIMITS_EXIT_CODE = 3


def limits_exceeded(metrics: dict) -> list[str]:
    """What a complete run's metrics say went past the plant's limits: each joint's peak torque
    over its limit, and the joint limits left."""
    if "tau_peak_abs_Nm" not in metrics:
        return []
    exceeded = [f"joint {joint} torque peaked at {peak:.4g} N.m, over its limit {limit:.4g} N.m"
                for joint, (peak, limit, over) in enumerate(zip(metrics["tau_peak_abs_Nm"], metrics["tau_limit_Nm"],
                                                                metrics["tau_limit_exceeded"]), start=1) if over]
    if metrics["joint_limits_left"]:
        exceeded.append(f"the joints left their limits (by {-metrics['joint_limit_margin_min_rad']:.4g} rad at "
                        f"t = {metrics['joint_limit_margin_min_time_s']:.3f} s)")
    return exceeded


class ProgressLine:
    """A progress line on the terminal for a run, rewritten at each tenth of it and at least every
    ``every`` seconds of wall time (a run in real time moves slowly), with the time elapsed and,
    once a second has passed, the time left at the pace so far. :meth:`end_line` ends a line left
    open, so that a message after it (an interrupt, an error) starts on a line of its own."""

    def __init__(self, stop_time: float, clock=time.monotonic, every: float = 1.0, stream=None):
        self.stop_time, self.clock, self.every = stop_time, clock, every
        self.stream = stream
        self.start = self.at = clock()
        self.tenth = -1
        self.open = False

    def __call__(self, t: float) -> None:
        fraction = min(1.0, t / self.stop_time) if self.stop_time > 0 else 1.0
        percent = int(100 * fraction)
        now = self.clock()
        if percent // 10 == self.tenth and now - self.at < self.every:
            return
        self.tenth, self.at = percent // 10, now
        elapsed = now - self.start
        timing = ""
        if elapsed >= 1.0:
            left = elapsed * (1.0 - fraction) / fraction if fraction > 0 else math.inf
            timing = f", {elapsed:.0f} s elapsed, {'?' if math.isinf(left) else f'about {left:.0f}'} s left"
        stream = self.stream or sys.stderr
        stream.write(f"\rsimulating: {percent:3d} % (t = {t:.3f} s){timing}\033[K")
        self.open = percent < 100
        if not self.open:
            stream.write("\n")
        stream.flush()

    def end_line(self) -> None:
        if self.open:
            (self.stream or sys.stderr).write("\n")
            self.open = False
