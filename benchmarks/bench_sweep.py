"""Sweep speed-up with 1 and 2 Dask worker processes, measured side by side in one run.

    python benchmarks/bench_sweep.py [--runs 16] [--repeats 3]

The same cases (a grid over controller.Kp[3] and plant.ma, the default task to 2.5 s) run
serially in this process, on a LocalCluster of 1 worker and of 2 workers; cluster start-up is
timed separately. Medians of the repeats.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from phantom_cosim.build import DEFAULT_BUILD_DIR, build_all
from phantom_cosim.runs import Executor
from phantom_cosim.sweep import make_cases, parse_variation, run_sweep


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    ssp = build_all(DEFAULT_BUILD_DIR, force=False)
    per_axis = max(1, args.runs // 2)
    cases = make_cases(ssp, [parse_variation(f"controller.Kp[3]=20:80:{per_axis}"),
                             parse_variation("plant.ma=+-20%:2")])
    print(f"{len(cases)} runs of 2.5 s at h = 1 ms; {os.cpu_count()} cores; {args.repeats} repeats, medians")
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
                    run_sweep(ssp, cases, Path(out), executor, stop_time=2.5)
                walls[label].append(time.perf_counter() - ready)
    base = statistics.median(walls["1 worker"])
    print("| executor | sweep wall (s) | cluster start (s) | speed-up vs 1 worker |")
    print("|---|---|---|---|")
    for label, values in walls.items():
        wall = statistics.median(values)
        start = f"{statistics.median(startup[label]):.2f}" if label in startup else "-"
        print(f"| {label} | {wall:.2f} | {start} | {base / wall:.2f} |")


if __name__ == "__main__":
    main()
