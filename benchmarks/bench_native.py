"""The Python-free FMUs against the pythonfmu FMUs, measured side by side in one run.

    python benchmarks/bench_native.py [--repeats 3] [--no-tune]

(1) the closed loop of the default task in the independent C host of tests/native_host (a
process without Python of its own; the pythonfmu FMUs start one), 3000 steps, the per-step
cost taken as the difference to a run of 0 steps, so process and interpreter start-up drop
out; (2) the project's master on each .ssp, the default loop for 20 s; (3) `phantom-cosim tune`
with 150 evaluations on 2 Dask workers. Runs of the two flavours alternate, so drifts in the
machine's load hit both; medians of the repeats.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent / "tests"
sys.path.insert(0, str(TESTS))

from helpers import MINIMAL_ENVIRONMENT  # noqa: E402
from phantom_cosim.fmu.binary import fmi2_headers  # noqa: E402
from phantom_cosim.fmu.build import BLOCKS, DEFAULT_BUILD_DIR, NATIVE_SSP_NAME, build_all  # noqa: E402
from phantom_cosim.master.parameters import resolve_parameters  # noqa: E402
from phantom_cosim.master.run import simulate  # noqa: E402
from phantom_cosim.master.ssp import load_system  # noqa: E402
from test_native_host import write_config  # noqa: E402

HOST_STEPS = 3000
MASTER_STOP = 20.0


def host_binary(folder: Path) -> Path:
    binary = folder / "host"
    subprocess.run(["gcc", "-O2", f"-I{fmi2_headers()}", "-o", str(binary), str(TESTS / "native_host" / "host.c"),
                    "-ldl", "-lpthread"], check=True)
    return binary


def host_wall(host: Path, config: Path, steps: int) -> float:
    """Wall time of the host process alone (its rows go to /dev/null)."""
    start = time.perf_counter()
    subprocess.run([str(host), str(config), str(steps), "0.001", "integer", "in-order"], check=True,
                   stdout=subprocess.DEVNULL, env=MINIMAL_ENVIRONMENT)
    return time.perf_counter() - start


def one_recorded(config: Path) -> Path:
    """The configuration recording the tip's x only: printing 15 numbers per step would cost
    the native loop more than its FMUs do."""
    lines = config.read_text().splitlines()
    recorded = [line for line in lines if line.startswith("record\t")]
    config.write_text("\n".join([line for line in lines if not line.startswith("record\t")] + recorded[:1]) + "\n")
    return config


def tune_wall(ssp: Path, out: Path) -> float:
    start = time.perf_counter()
    subprocess.run(["phantom-cosim", "tune", "--ssp", str(ssp), "--workers", "2", "--max-evaluations", "150",
                    "--out", str(out)], check=True, capture_output=True)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-tune", action="store_true", help="leave out the tuning runs (about 90 s)")
    args = parser.parse_args()
    python_ssp = build_all(DEFAULT_BUILD_DIR, force=False)
    flavours = {"pythonfmu": (python_ssp, DEFAULT_BUILD_DIR / "fmus"),
                "native": (python_ssp.with_name(NATIVE_SSP_NAME), DEFAULT_BUILD_DIR / "native")}
    print(f"machine: {platform.node()}, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}; {date.today()}; {args.repeats} repeats, medians")
    with tempfile.TemporaryDirectory(prefix="bench_native_") as work:
        work = Path(work)
        host = host_binary(work)
        configs = {}
        for name, (ssp, folder) in flavours.items():
            (work / name).mkdir()
            with load_system(ssp) as system:
                fmus = {block.component: folder / block.fmu_name for block in BLOCKS}
                configs[name] = one_recorded(write_config((system, resolve_parameters(system)), fmus, work / name,
                                                          "file:///"))
        walls = {name: {"start": [], "loop": [], "master": []} for name in flavours}
        for _ in range(args.repeats):
            for name, (ssp, _) in flavours.items():
                walls[name]["start"].append(host_wall(host, configs[name], 0))
                walls[name]["loop"].append(host_wall(host, configs[name], HOST_STEPS))
                start = time.perf_counter()
                simulate(ssp, stop_time=MASTER_STOP, keep_rows=False)
                walls[name]["master"].append(time.perf_counter() - start)
        median = {name: {k: statistics.median(v) for k, v in parts.items()} for name, parts in walls.items()}
        step = {name: (m["loop"] - m["start"]) / HOST_STEPS for name, m in median.items()}
        master_step = {name: m["master"] / (MASTER_STOP / 1e-3) for name, m in median.items()}
        print(f"\nC host, default loop, {HOST_STEPS} steps of 1 ms:")
        print("| FMUs | process with 0 steps (s) | with 3000 steps (s) | per step (us) |")
        print("|---|---|---|---|")
        for name, m in median.items():
            print(f"| {name} | {m['start']:.3f} | {m['loop']:.3f} | {step[name] * 1e6:.2f} |")
        print(f"per-step ratio pythonfmu / native: {step['pythonfmu'] / step['native']:.1f}")
        print(f"\nproject master, default loop for {MASTER_STOP:g} s (20000 steps):")
        print("| FMUs | wall (s) | per step (us) |")
        print("|---|---|---|")
        for name, m in median.items():
            print(f"| {name} | {m['master']:.3f} | {master_step[name] * 1e6:.1f} |")
        print(f"ratio pythonfmu / native: {median['pythonfmu']['master'] / median['native']['master']:.1f}")
        if not args.no_tune:
            tunes = {name: tune_wall(ssp, work / f"tune-{name}") for name, (ssp, _) in flavours.items()}
            print("\nphantom-cosim tune, 150 evaluations, 2 workers (one run each):")
            for name, wall in tunes.items():
                print(f"| {name} | {wall:.1f} s |")
            print(f"ratio pythonfmu / native: {tunes['pythonfmu'] / tunes['native']:.1f}")


if __name__ == "__main__":
    main()
