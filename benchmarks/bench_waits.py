"""What a user waits for, per flavour of the FMUs: a run, a sweep and a tune, as the command line runs them.

    python benchmarks/bench_waits.py [--quick] [--build-dir build]

Each command's wall time in a fresh process (Python's start and the imports included, as a user
waits), the three flavours' .ssp files alternated and each command repeated; medians. The
default: `run` of the default task (3 s), `sweep` of 16 runs of it (Kp[1] at 16 values, serial),
`tune` of 150 evaluations (serial). --quick: a 0.1 s run, a sweep of 2 runs of 0.1 s, a tune of
1 evaluation at 1 m/s, once each.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

from options import benchmark_parser, run_benchmark

from phantom_cosim.fmu.build import FMI3_SSP_NAME, NATIVE_SSP_NAME, SSP_NAME, build_all

FLAVOURS = {"pythonfmu": SSP_NAME, "Python-free FMI 2.0": NATIVE_SSP_NAME, "Python-free FMI 3.0": FMI3_SSP_NAME}
COMMANDS = {  # name: (arguments, quick arguments)
    "run, default task (3 s)": (["run"], ["run", "--stop-time", "0.1"]),
    "sweep, 16 runs of the default task": (["sweep", "--vary", "controller.Kp[1]=60:140:16", "--workers", "0"],
                                           ["sweep", "--vary", "controller.Kp[1]=60:140:2", "--workers", "0",
                                            "--stop-time", "0.1"]),
    "tune, 150 evaluations": (["tune", "--workers", "0", "--max-evaluations", "150"],
                              ["tune", "--workers", "0", "--max-evaluations", "1", "--speed", "1"]),
}
REPEATS, QUICK_REPEATS = 3, 1


def wall(arguments: list[str], ssp: Path, out: Path) -> float:
    start = time.perf_counter()
    completed = subprocess.run([sys.executable, "-m", "phantom_cosim", *arguments, "--ssp", str(ssp), "--out",
                                str(out)], capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if completed.returncode != 0:
        raise SystemExit(f"{' '.join(arguments)} on {ssp.name} failed: {completed.stderr.strip()[-1000:]}")
    return seconds


def main() -> int:
    args = benchmark_parser(__doc__).parse_args()
    build_dir = build_all(args.build_dir, force=False).parent
    repeats = QUICK_REPEATS if args.quick else REPEATS
    print(f"what a user waits for (wall s, median of {repeats}, Python {sys.version.split()[0]}, {date.today()}):")
    print("| command | " + " | ".join(FLAVOURS) + " |")
    print("|---|" + "---|" * len(FLAVOURS))
    with tempfile.TemporaryDirectory() as scratch:
        for command, (name, (arguments, quick)) in enumerate(COMMANDS.items()):
            times: dict[str, list[float]] = {flavour: [] for flavour in FLAVOURS}
            for repeat in range(repeats):
                for index, (flavour, ssp_name) in enumerate(FLAVOURS.items()):  # alternated: a drift hits each alike
                    out = Path(scratch) / f"{command}-{index}-{repeat}"
                    times[flavour].append(wall(quick if args.quick else arguments, build_dir / ssp_name, out))
            print(f"| {name} | " + " | ".join(f"{statistics.median(times[f]):.2f}" for f in FLAVOURS) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
