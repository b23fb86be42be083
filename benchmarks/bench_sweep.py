"""Sweep speed with 1 and 2 Dask worker processes, and what reusing the FMU instances saves,
measured side by side in one run.

    python benchmarks/bench_sweep.py [--runs 16] [--repeats 3] [--quick]

The same cases (a grid over controller.Kp[3] and plant.ma, the default task to 2.5 s) run
serially in this process, on a LocalCluster of 1 worker and of 2 workers; cluster start-up is
timed separately. Then the same runs in this process with the FMU instances kept between runs
and reset (what every run does now) against instantiating and freeing them for every run.
Medians of the repeats. --quick: 2 runs of 0.05 s, one repeat.
"""

from __future__ import annotations

import os
import statistics
import tempfile
import time
from pathlib import Path

from options import benchmark_parser, run_benchmark

from phantom_cosim.app.runs import Executor, case_values
from phantom_cosim.app.sweep import run_sweep
from phantom_cosim.app.sweep_cases import make_cases, parse_variation
from phantom_cosim.fmu.build import build_all
from phantom_cosim.master.instances import InstancePool
from phantom_cosim.master.run import run_system
from phantom_cosim.master.ssp import load_system

STOPS = {"full": 2.5, "quick": 0.05}  # of each run


def pool_against_fresh(ssp: Path, cases: list[dict], stop: float, repeats: int) -> None:
    """Seconds per run with instances reset between runs and with new instances per run."""
    pool = InstancePool()
    walls = {"instances kept and reset (fmi2Reset)": [], "instantiated and freed per run": []}
    with load_system(ssp) as system:
        values = [case_values(system, case) for case in cases]
        run_system(system, values[0], stop_time=stop, pool=pool)  # fills the pool
        for _ in range(repeats):
            for label, lender in zip(walls, (pool, None)):
                begin = time.perf_counter()
                for assigned in values:
                    run_system(system, assigned, stop_time=stop, pool=lender)
                walls[label].append((time.perf_counter() - begin) / len(values))
    print(f"\n{len(cases)} runs in this process, seconds per run:")
    print("| instances | s per run |")
    print("|---|---|")
    for label, values in walls.items():
        print(f"| {label} | {statistics.median(values):.4f} |")


def main():
    parser = benchmark_parser(__doc__)
    parser.add_argument("--runs", type=int, default=16, help="(2 with --quick)")
    parser.add_argument("--repeats", type=int, default=3, help="(1 with --quick)")
    args = parser.parse_args()
    if args.quick:
        args.runs, args.repeats = 2, 1
    stop = STOPS["quick" if args.quick else "full"]
    ssp = build_all(args.build_dir, force=False)
    per_axis = max(1, args.runs // 2)
    cases = make_cases(ssp, [parse_variation(f"controller.Kp[3]=20:80:{per_axis}"),
                             parse_variation("plant.ma=+-20%:2")])
    print(f"{len(cases)} runs of {stop:g} s at h = 1 ms; {os.cpu_count()} cores; {args.repeats} repeats, medians")
    walls = {"serial (this process)": [], "1 worker": [], "2 workers": []}
    startup = {"1 worker": [], "2 workers": []}
    for _ in range(args.repeats):
        for label, workers in (("serial (this process)", 0), ("1 worker", 1), ("2 workers", 2)):
            begin = time.perf_counter()
            with Executor(workers) as executor:
                ready = time.perf_counter()
                if workers:
                    startup[label].append(ready - begin)
                with tempfile.TemporaryDirectory() as out:
                    run_sweep(ssp, cases, Path(out), executor, stop_time=stop)
                walls[label].append(time.perf_counter() - ready)
    base = statistics.median(walls["1 worker"])
    print("| executor | sweep wall (s) | runs per second | cluster start (s) | speed-up vs 1 worker |")
    print("|---|---|---|---|---|")
    for label, values in walls.items():
        wall = statistics.median(values)
        start = f"{statistics.median(startup[label]):.2f}" if label in startup else "-"
        print(f"| {label} | {wall:.2f} | {len(cases) / wall:.1f} | {start} | {base / wall:.2f} |")
    pool_against_fresh(ssp, cases, stop, args.repeats)


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
