"""The Python-free FMUs against the pythonfmu FMUs, measured side by side in one run.

    python benchmarks/bench_native.py [--repeats 3] [--no-tune] [--quick]

(1) the closed loop of the default task in the independent C host of tests/native_host (a
process without Python of its own; the pythonfmu FMUs start one), 3000 steps, the per-step
cost taken as the difference to a run of 0 steps made just before it, so process and
interpreter start-up drop out. That difference is a number only when it exceeds the noise,
the spread of the 0-step runs over the repeats (at least 3); below it the table says so;
(2) the project's master on each .ssp, the default loop for 20 s; (3) `phantom-cosim tune`
with 150 evaluations on 2 Dask workers. Runs of the two flavours alternate, so drifts in the
machine's load hit both; medians of the repeats. --quick: 300 host steps, 0.05 s in the
master, 2 evaluations on 1 worker with the trajectories run at 1 m/s (runs of 0.7 s).
"""

from __future__ import annotations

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

from options import benchmark_parser, run_benchmark  # noqa: E402

from helpers import MINIMAL_ENVIRONMENT  # noqa: E402
from phantom_cosim.app.tune import TUNING_SPEED  # noqa: E402
from phantom_cosim.fmu.binary import fmi2_headers  # noqa: E402
from phantom_cosim.fmu.build import BLOCKS, NATIVE_SSP_NAME, build_all  # noqa: E402
from phantom_cosim.master.parameters import resolve_parameters  # noqa: E402
from phantom_cosim.master.run import simulate  # noqa: E402
from phantom_cosim.master.ssp import load_system  # noqa: E402
from test_native_host import write_config  # noqa: E402

# (C host steps, master's stop time in s, tuning evaluations, workers and speed in m/s)
SIZES = {"full": (3000, 20.0, 150, 2, TUNING_SPEED), "quick": (300, 0.05, 2, 1, 1.0)}
MIN_REPEATS = 3  # fewer give no spread of the 0-step runs to tell the per-step cost from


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


def per_step_cost(starts: list[float], loops: list[float], steps: int) -> tuple[float | None, float]:
    """(seconds per step, or None when the loop's extra time is within the noise; the noise in
    seconds): the median of each repeat's loop wall less the 0-step wall measured just before
    it, against the spread of the 0-step walls over the repeats."""
    noise = max(starts) - min(starts)
    extra = statistics.median(loop - start for start, loop in zip(starts, loops))
    return (extra / steps if extra > noise else None), noise


def tune_wall(ssp: Path, out: Path, evaluations: int, workers: int, speed: float) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "phantom_cosim", "tune", "--ssp", str(ssp), "--workers", str(workers),
                    "--speed", repr(speed), "--max-evaluations", str(evaluations), "--out", str(out)], check=True,
                   capture_output=True)
    return time.perf_counter() - start


def main():
    parser = benchmark_parser(__doc__)
    parser.add_argument("--repeats", type=int, default=MIN_REPEATS, help=f"at least {MIN_REPEATS}")
    parser.add_argument("--no-tune", action="store_true", help="leave out the tuning runs (about 90 s)")
    args = parser.parse_args()
    if args.repeats < MIN_REPEATS:
        parser.error(f"--repeats {args.repeats}: at least {MIN_REPEATS} are needed to tell the per-step cost "
                     "from the noise of the process start")
    host_steps, master_stop, tune_evaluations, tune_workers, tune_speed = SIZES["quick" if args.quick else "full"]
    python_ssp = build_all(args.build_dir, force=False)
    flavours = {"pythonfmu": (python_ssp, args.build_dir / "fmus"),
                "native": (python_ssp.with_name(NATIVE_SSP_NAME), args.build_dir / "native")}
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
                walls[name]["loop"].append(host_wall(host, configs[name], host_steps))
                start = time.perf_counter()
                simulate(ssp, stop_time=master_stop, keep_rows=False)
                walls[name]["master"].append(time.perf_counter() - start)
        median = {name: {k: statistics.median(v) for k, v in parts.items()} for name, parts in walls.items()}
        step = {name: per_step_cost(parts["start"], parts["loop"], host_steps) for name, parts in walls.items()}
        master_steps = round(master_stop / 1e-3)
        print(f"\nC host, default loop, {host_steps} steps of 1 ms:")
        print(f"| FMUs | process with 0 steps (s) | with {host_steps} steps (s) | 0-step spread (s) | per step (us) |")
        print("|---|---|---|---|---|")
        for name, m in median.items():
            cost, noise = step[name]
            shown = f"{cost * 1e6:.2f}" if cost is not None else "below the noise"
            print(f"| {name} | {m['start']:.3f} | {m['loop']:.3f} | {noise:.3f} | {shown} |")
        if step["pythonfmu"][0] is not None and step["native"][0] is not None:
            print(f"per-step ratio pythonfmu / native: {step['pythonfmu'][0] / step['native'][0]:.1f}")
        else:
            print("per-step ratio pythonfmu / native: none, a per-step cost is below the noise "
                  "(more steps or a quieter machine)")
        print(f"\nproject master, default loop for {master_stop:g} s ({master_steps} steps):")
        print("| FMUs | wall (s) | per step (us) |")
        print("|---|---|---|")
        for name, m in median.items():
            print(f"| {name} | {m['master']:.3f} | {m['master'] / master_steps * 1e6:.1f} |")
        print(f"ratio pythonfmu / native: {median['pythonfmu']['master'] / median['native']['master']:.1f}")
        if not args.no_tune:
            tunes = {name: tune_wall(ssp, work / f"tune-{name}", tune_evaluations, tune_workers, tune_speed)
                     for name, (ssp, _) in flavours.items()}
            print(f"\nphantom-cosim tune, {tune_evaluations} evaluations, {tune_workers} worker"
                  f"{'s' if tune_workers > 1 else ''} (one run each):")
            for name, wall in tunes.items():
                print(f"| {name} | {wall:.1f} s |")
            print(f"ratio pythonfmu / native: {tunes['pythonfmu'] / tunes['native']:.1f}")


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
