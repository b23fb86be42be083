"""The FMI 3.0 system against its FMI 2.0 twin (both Python-free) in the project's master,
measured side by side in one run.

    python benchmarks/bench_fmi3.py [--repeats 5]

(1) FMI calls per macro step, counted at the functions the master calls (its timed path, where
every call goes through Python): an FMI 3.0 array travels in one call with the other arrays of
its type, an FMI 2.0 vector in one call per type as well, so the counts tell whether arrays
save calls; (2) the wall time of the default loop for 20 s with the native step plan (the
default) and (3) with the timed Python path, per step. Runs of the two systems alternate, so
drifts in the machine's load hit both; medians of the repeats.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from datetime import date

from phantom_cosim.fmu.build import DEFAULT_BUILD_DIR, FMI3_SSP_NAME, NATIVE_SSP_NAME, build_all
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.run import run_system
from phantom_cosim.master.ssp import load_system

STOP = 20.0
STEP = 1e-3


class CallCounter(dict):
    """A timing dictionary that also counts how often each kind of call added to it."""

    def __init__(self):
        super().__init__()
        self.calls: dict[str, int] = {}

    def __setitem__(self, key, value):
        self.calls[key] = self.calls.get(key, 0) + 1
        super().__setitem__(key, value)


def wall(system, values, timing=None) -> float:
    start = time.perf_counter()
    run_system(system, values, stop_time=STOP, keep_rows=False, timing=timing)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    build_all(DEFAULT_BUILD_DIR, force=False)
    names = {"FMI 2.0": NATIVE_SSP_NAME, "FMI 3.0": FMI3_SSP_NAME}
    print(f"machine: {platform.node()}, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}; {date.today()}; {args.repeats} repeats, medians")
    systems = {label: load_system(DEFAULT_BUILD_DIR / name) for label, name in names.items()}
    try:
        values = {label: resolve_parameters(system) for label, system in systems.items()}
        steps = round(STOP / STEP)
        calls = {}
        for label, system in systems.items():
            counter = CallCounter()
            run_system(system, values[label], stop_time=1.0, keep_rows=False, timing=counter)
            calls[label] = {key: count / round(1.0 / STEP) for key, count in counter.calls.items()}
        print("\nFMI calls per macro step (1 s of the default task, counted at each call):")
        print("| system | " + " | ".join(sorted(calls["FMI 2.0"])) + " | all |")
        print("|---" * (len(calls["FMI 2.0"]) + 2) + "|")
        for label, counts in calls.items():
            print(f"| {label} | " + " | ".join(f"{counts.get(k, 0):.2f}" for k in sorted(calls["FMI 2.0"]))
                  + f" | {sum(counts.values()):.2f} |")
        walls = {label: {"native plan": [], "Python path": []} for label in systems}
        for _ in range(args.repeats):
            for label, system in systems.items():
                walls[label]["native plan"].append(wall(system, values[label]))
                walls[label]["Python path"].append(wall(system, values[label], timing={}))
        median = {label: {k: statistics.median(v) for k, v in parts.items()} for label, parts in walls.items()}
        print(f"\nproject master, default loop for {STOP:g} s ({steps} steps of {STEP:g} s):")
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
    main()
