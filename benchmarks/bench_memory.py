"""Peak memory of `phantom-cosim run` against the simulated duration, side by side.

    python benchmarks/bench_memory.py [--stop-times 20,200,600] [--quick]

Each run is a child process (`phantom-cosim run --stop-time S` of the default task at 1 ms, to a
temporary folder); its peak resident set size comes from the kernel's accounting of that child
(os.wait4). Prints the peak, its ratio to the shortest run's, the wall time and the size of
results.csv. --quick: runs of 0.05 and 0.1 s (in place of --stop-times).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from options import benchmark_parser, run_benchmark

from phantom_cosim.fmu.build import build_all

QUICK_STOP_TIMES = "0.05,0.1"


def peak_of_run(ssp: Path, stop: float) -> tuple[float, float, int]:
    out = Path(tempfile.mkdtemp(prefix="phantom_cosim_bench_memory_"))
    command = [sys.executable, "-m", "phantom_cosim.app.cli", "run", "--ssp", str(ssp), "--out", str(out),
               "--stop-time", repr(stop)]
    try:
        begin = time.perf_counter()
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(process.pid, 0)
        wall = time.perf_counter() - begin
        if os.waitstatus_to_exitcode(status) != 0:
            raise SystemExit(f"{' '.join(command)} failed: {process.stderr.read().decode()[-2000:]}")
        return usage.ru_maxrss / 1024.0, wall, (out / "results.csv").stat().st_size
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main():
    parser = benchmark_parser(__doc__)
    parser.add_argument("--stop-times", default="20,200,600", help=f"seconds, comma-separated ({QUICK_STOP_TIMES} "
                        "with --quick)")
    args = parser.parse_args()
    ssp = build_all(args.build_dir, force=False)
    stops = [float(s) for s in (QUICK_STOP_TIMES if args.quick else args.stop_times).split(",")]
    print(f"{'stop (s)':>9}{'steps':>10}{'peak RSS (MB)':>15}{'ratio':>8}{'wall (s)':>10}{'results.csv (MB)':>18}")
    first = None
    for stop in stops:
        peak, wall, size = peak_of_run(ssp, stop)
        first = first or peak
        print(f"{stop:>9g}{round(stop / 1e-3):>10}{peak:>15.1f}{peak / first:>8.2f}{wall:>10.1f}{size / 1e6:>18.1f}",
              flush=True)


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
