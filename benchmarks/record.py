"""Run the benchmarks whose output the documentation's speed page shows, each with --record.

    python benchmarks/record.py [NAME ...] [--build-dir build]

Each writes docs/figures/<name>.md (what it printed, with the date, the command and the commit);
commit those files. Without names, every one of RECORDED, one after the other (12 minutes on
2 quiet cores on 2026-12-22); it stops at the first that fails, leaving the figures of that one as they were.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from phantom_cosim.fmu.build import DEFAULT_BUILD_DIR

HERE = Path(__file__).resolve().parent
# The speed page's order: from instruction counts (which a shared machine cannot disturb) to wall times.
RECORDED = ("bench_instructions", "bench_waits", "bench_native", "bench_fmi3", "bench_cosim", "bench_sweep",
            "bench_tune", "bench_realtime", "bench_memory", "accuracy")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help=f"benchmarks to record (default: all of {', '.join(RECORDED)})")
    parser.add_argument("--build-dir", type=Path, default=DEFAULT_BUILD_DIR, help="the build folder (default: build/)")
    args = parser.parse_args()
    unknown = [name for name in args.names if name not in RECORDED]
    if unknown:
        parser.error(f"not a recorded benchmark: {', '.join(unknown)} (recorded: {', '.join(RECORDED)})")
    build_dir = [] if args.build_dir == DEFAULT_BUILD_DIR else ["--build-dir", str(args.build_dir)]
    for name in args.names or RECORDED:
        print(f"record: {name}", flush=True)
        completed = subprocess.run([sys.executable, str(HERE / f"{name}.py"), "--record", *build_dir])
        if completed.returncode != 0:
            print(f"record: {name} failed (exit {completed.returncode}); its figures are unchanged", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
