"""The FMI 3.0 system against its FMI 2.0 twin (both Python-free) in the project's master,
measured side by side in one run.

    python benchmarks/bench_fmi3.py [--repeats 5] [--quick]

(1) FMI calls per macro step, counted at the functions the master calls (its timed path, where
every call goes through Python): an FMI 3.0 array travels in one call with the other arrays of
its type, an FMI 2.0 vector in one call per type as well, so the counts tell whether arrays
save calls; (2) the wall time of the default loop for 20 s with the native step plan (the
default) and (3) with the timed Python path, per step. Runs of the two systems alternate, so
drifts in the machine's load hit both; medians of the repeats. --quick: 0.05 s counted, 0.05 s
timed, one repeat.
"""

from __future__ import annotations

import platform
import statistics
import time
from datetime import date

from options import benchmark_parser, run_benchmark

from phantom_cosim.fmu.build import FMI3_SSP_NAME, NATIVE_SSP_NAME, build_all
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.run import run_system
from phantom_cosim.master.ssp import load_system

STEP = 1e-3
# (seconds of the default task with the calls counted, seconds timed)
SIZES = {"full": (1.0, 20.0), "quick": (0.05, 0.05)}


class CallCounter(dict):
    """A timing dictionary that also counts how often each kind of call added to it."""

    def __init__(self):
        super().__init__()
        self.calls: dict[str, int] = {}

    def __setitem__(self, key, value):
        self.calls[key] = self.calls.get(key, 0) + 1
        super().__setitem__(key, value)


def wall(system, values, stop: float, timing=None) -> float:
    start = time.perf_counter()
    run_system(system, values, stop_time=stop, keep_rows=False, timing=timing)
    return time.perf_counter() - start


def main():
    parser = benchmark_parser(__doc__)
    parser.add_argument("--repeats", type=int, default=5, help="(1 with --quick)")
    args = parser.parse_args()
    if args.quick:
        args.repeats = 1
    counted, stop = SIZES["quick" if args.quick else "full"]
    build_all(args.build_dir, force=False)
    names = {"FMI 2.0": NATIVE_SSP_NAME, "FMI 3.0": FMI3_SSP_NAME}
    print(f"machine: {platform.node()}, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}; {date.today()}; {args.repeats} repeats, medians")
    systems = {label: load_system(args.build_dir / name) for label, name in names.items()}
    try:
        values = {label: resolve_parameters(system) for label, system in systems.items()}
        steps = round(stop / STEP)
        calls = {}
        for label, system in systems.items():
            counter = CallCounter()
            run_system(system, values[label], stop_time=counted, keep_rows=False, timing=counter)
            calls[label] = {key: count / round(counted / STEP) for key, count in counter.calls.items()}
        print(f"\nFMI calls per macro step ({counted:g} s of the default task, counted at each call):")
        print("| system | " + " | ".join(sorted(calls["FMI 2.0"])) + " | all |")
        print("|---" * (len(calls["FMI 2.0"]) + 2) + "|")
        for label, counts in calls.items():
            print(f"| {label} | " + " | ".join(f"{counts.get(k, 0):.2f}" for k in sorted(calls["FMI 2.0"]))
                  + f" | {sum(counts.values()):.2f} |")
        walls = {label: {"native plan": [], "Python path": []} for label in systems}
        for _ in range(args.repeats):
            for label, system in systems.items():
                walls[label]["native plan"].append(wall(system, values[label], stop))
                walls[label]["Python path"].append(wall(system, values[label], stop, timing={}))
        median = {label: {k: statistics.median(v) for k, v in parts.items()} for label, parts in walls.items()}
        print(f"\nproject master, default loop for {stop:g} s ({steps} steps of {STEP:g} s):")
        print("| system | native plan: wall (s) | per step (us) | Python path: wall (s) | per step (us) |")
        print("|---|---|---|---|---|")
        for label, m in median.items():
            print(f"| {label} | {m['native plan']:.3f} | {m['native plan'] / steps * 1e6:.1f} | "
                  f"{m['Python path']:.3f} | {m['Python path'] / steps * 1e6:.1f} |")
        for path in ("native plan", "Python path"):
            print(f"ratio FMI 3.0 / FMI 2.0, {path}: {median['FMI 3.0'][path] / median['FMI 2.0'][path]:.2f}")
    finally:
        for system in systems.values():
            system.close()


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
