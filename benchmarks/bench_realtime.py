"""How well the master holds the wall clock at 1 kHz, side by side in one run.

    python benchmarks/bench_realtime.py [--stop-time 3] [--factors 1,2,4,8] [--quick]

The default task at h = 1 ms, unpaced (as fast as it goes) and paced at each factor, the runs
alternating. For each: wall time of the stepping (from the first step to the last point,
set-up excluded), its ratio to the paced target, steps late, the worst lateness and the
jitter of each step's start against its deadline (p50, p99). --quick: 0.05 s at factors 1 and 2
(in place of --stop-time and --factors).
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np
from options import benchmark_parser, run_benchmark

from phantom_cosim import Execution, StepTimer
from phantom_cosim.fmu.build import build_all

QUICK_STOP_TIME, QUICK_FACTORS = 0.05, "1,2"


def stepping_wall(ssp, stop: float, factor: float | None) -> tuple[float, dict | None, np.ndarray]:
    with Execution.from_ssp(ssp, real_time=factor) as execution:
        timer = execution.add_observer(StepTimer())
        execution.initialize()
        begin = time.perf_counter()
        execution.simulate_until(stop)
        wall = time.perf_counter() - begin
        paced = execution.pacer.statistics() if execution.pacer is not None else None
    return wall, paced, timer.step_seconds()


def main():
    parser = benchmark_parser(__doc__)
    parser.add_argument("--stop-time", type=float, default=3.0, help=f"seconds ({QUICK_STOP_TIME:g} with --quick)")
    parser.add_argument("--factors", default="1,2,4,8", help=f"comma-separated ({QUICK_FACTORS} with --quick)")
    args = parser.parse_args()
    if args.quick:
        args.stop_time, args.factors = QUICK_STOP_TIME, QUICK_FACTORS
    ssp = build_all(args.build_dir, force=False)
    factors = [float(f) for f in args.factors.split(",")]
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"{args.stop_time:g} s of the default task at h = 1 ms")
    unpaced, steps = stepping_wall(ssp, args.stop_time, None)[::2]
    print(f"unpaced: {unpaced:.3f} s, real-time factor {args.stop_time / unpaced:.1f}; macro step median "
          f"{np.median(steps) * 1e6:.1f} us, p99 {np.percentile(steps, 99) * 1e6:.1f} us, "
          f"max {steps.max() * 1e6:.0f} us")
    print(f"{'factor':>7}{'target (s)':>12}{'wall (s)':>10}{'wall/target':>13}{'late':>11}{'worst late (us)':>17}"
          f"{'jitter p50 (us)':>17}{'p99 (us)':>10}")
    for factor in factors:
        wall, paced, _ = stepping_wall(ssp, args.stop_time, factor)
        target = args.stop_time / factor
        late = f"{paced['steps_late']}/{paced['steps']}"
        print(f"{factor:>7g}{target:>12.3f}{wall:>10.3f}{wall / target:>13.4f}{late:>11}"
              f"{paced['worst_lateness_s'] * 1e6:>17.0f}{paced['start_jitter_p50_s'] * 1e6:>17.1f}"
              f"{paced['start_jitter_p99_s'] * 1e6:>10.1f}")


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
