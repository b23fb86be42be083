"""Co-simulation speed, measured side by side in one process run.

    python benchmarks/bench_cosim.py [--repeats 5] [--quick]

Runs the default task (2 s at a 1 ms communication step) with (1) this project's master,
(2) fmpy's simulate_ssp, (3) libcosimpy, (4) the in-process loop without FMUs; prints wall
time, real-time factor, median and 99th-percentile macro-step cost and the ratios; then the
whole call from the .ssp file (simulate() against simulate_ssp, in this process and each in
a fresh interpreter), the cost of single FMI calls through pythonfmu's binary and the
project's, the master's step broken down by FMU call, how the cost grows with duration and
step, and the plant's doStep cost against its accuracy for each sub-step setting. Medians of
the repeats. --quick: a 0.05 s task, one repeat, a tenth of the FMI calls.
"""

from __future__ import annotations

import json
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

import numpy as np
from accuracy import plant_settings
from options import benchmark_parser, run_benchmark

# Imported before any FMU runs here: a slave's import of pythonfmu would otherwise bring in the
# copy bundled in the FMU, which has no binaries to build FMUs with.
from pythonfmu import FmuBuilder

from phantom_cosim.app.reference import LoopSetup, simulate_in_process
from phantom_cosim.fmu.build import BLOCKS, PACKAGE_DIR, build_all
from phantom_cosim.fmu.bundle import RUNTIME_PARTS
from phantom_cosim.master import interop
from phantom_cosim.master.interop import fmpy_parameter_set
from phantom_cosim.master.observers import Observer
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.run import run_system, simulate
from phantom_cosim.master.ssp import load_system

STEP = 1e-3
STOPS = {"full": 2.0, "quick": 0.05}  # of the default task


class StepClock:
    """Time stamps taken after every macro step."""

    def __init__(self):
        self.stamps = [time.perf_counter()]

    def __call__(self, *_):
        self.stamps.append(time.perf_counter())

    def costs(self) -> np.ndarray:
        return np.diff(self.stamps)


class MasterClock(StepClock, Observer):
    """A StepClock the master calls at every point after the first, as it happens: a live
    observer, as the other runners' callbacks are (without one the master runs stretches of
    steps in one native call, and a stamp per stretch would time no step)."""

    def __init__(self):
        super().__init__()
        self._first = True

    def record(self, t, signals):
        if self._first:
            self._first = False
        else:
            self()


def run_master(system, values, stop, step=STEP):
    clock = MasterClock()
    run_system(system, values, stop_time=stop, step=step, observers=(clock,))
    return clock


def run_fmpy(system, values, stop, step=STEP):
    import fmpy.ssp.simulation as fmpy_ssp

    clock = StepClock()
    original = fmpy_ssp.do_step
    components = list(system.components)  # fmpy steps them in SSD order

    def timed_do_step(component, t, h):
        if component.name == components[0] and t > system.start_time:
            clock()  # a new macro step begins: the previous one is over
        return original(component, t, h)

    fmpy_ssp.do_step = timed_do_step
    try:
        fmpy_ssp.simulate_ssp(str(system.ssp_path), start_time=system.start_time, stop_time=stop,
                              step_size=step, parameter_set=fmpy_parameter_set(values))
    finally:
        fmpy_ssp.do_step = original
    clock()
    return clock


def run_libcosim(system, values, stop, step=STEP):
    clock = StepClock()
    interop.run_libcosim(system, {}, stop, step, record=[], on_step=clock)
    return clock


def run_in_process(system, values, stop, step=STEP):
    setup = LoopSetup.from_system(system, values)
    clock = StepClock()
    simulate_in_process(setup, system.start_time + step * np.arange(int(round(stop / step)) + 1), on_step=clock)
    return clock


RUNNERS = {"project master": run_master, "fmpy simulate_ssp": run_fmpy, "libcosimpy": run_libcosim,
           "in-process loop": run_in_process}


# Each whole call in a fresh interpreter: its start, its imports, reading the .ssp, every
# instantiation and the run. The project's finds the FMUs unpacked in its cache; fmpy unpacks
# them each time. The fmpy child builds its parameter set itself, so it never imports the project.
FRESH_PROJECT = ("from phantom_cosim.master.run import simulate; import sys; "
                 "simulate(sys.argv[1], stop_time=float(sys.argv[2]))")
FRESH_FMPY = """
import json, sys
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet
values = json.loads(sys.argv[3])
parameters = ParameterSet(name="p", parameters=[Parameter(name=k, value=v) for k, v in values.items()])
simulate_ssp(sys.argv[1], start_time=0.0, stop_time=float(sys.argv[2]), step_size=1e-3, parameter_set=parameters)
"""


def whole_calls(system, values, stop: float, repeats: int) -> None:
    """simulate() against fmpy's simulate_ssp from the .ssp file, set-up included."""
    import fmpy.ssp.simulation as fmpy_ssp

    path = str(system.ssp_path)
    flat = {f"{c}.{n}": v for c, assigned in values.items() for n, v in assigned.items()}
    walls = {"in this process": ([], []), "fresh interpreter": ([], [])}
    for _ in range(repeats):
        begin = time.perf_counter()
        simulate(path, stop_time=stop)
        middle = time.perf_counter()
        fmpy_ssp.simulate_ssp(path, start_time=system.start_time, stop_time=stop, step_size=STEP,
                              parameter_set=fmpy_parameter_set(values))
        walls["in this process"][0].append(middle - begin)
        walls["in this process"][1].append(time.perf_counter() - middle)
        for code, args, column in ((FRESH_PROJECT, [path, repr(stop)], 0),
                                   (FRESH_FMPY, [path, repr(stop), json.dumps(flat)], 1)):
            begin = time.perf_counter()
            subprocess.run([sys.executable, "-c", code, *args], check=True)
            walls["fresh interpreter"][column].append(time.perf_counter() - begin)
    print(f"\nwhole call from the .ssp file, {stop:g} s task, set-up included (medians of {repeats}):")
    print("| where | simulate() (s) | fmpy simulate_ssp (s) | fmpy / simulate() |")
    print("|---|---|---|---|")
    for where, (ours, theirs) in walls.items():
        mine, fmpy_wall = statistics.median(ours), statistics.median(theirs)
        print(f"| {where} | {mine:.3f} | {fmpy_wall:.3f} | {fmpy_wall / mine:.2f} |")


def pythonfmu_package(destination: Path) -> Path:
    """The package as pythonfmu's own binary imports it (destination/phantom_cosim), for the
    comparison below."""
    package = destination / "phantom_cosim"
    package.mkdir()
    for name in ("__init__.py", *RUNTIME_PARTS):
        source = PACKAGE_DIR / name
        if source.is_dir():
            shutil.copytree(source, package / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(source, package / name)
    return package


def fmi_call_floor(build_dir: Path, quick: bool) -> None:
    """Single FMI calls into the LinePlanner through pythonfmu's binary and the project's."""
    block = next(b for b in BLOCKS if b.component == "planner")
    with tempfile.TemporaryDirectory() as work:
        stage = Path(work) / "stage"
        stage.mkdir()
        pythonfmu_fmu = FmuBuilder.build_FMU(block.script, dest=Path(work) / block.fmu_name,
                                             project_files=[pythonfmu_package(stage)], needsExecutionTool=False)
        completed = subprocess.run([sys.executable, str(Path(__file__).with_name("fmi_floor.py")),
                                    str(pythonfmu_fmu), str(build_dir / "fmus" / block.fmu_name)]
                                   + ["--quick"] * quick, capture_output=True, text=True)
    if completed.returncode != 0:
        raise RuntimeError(f"fmi_floor.py failed:\n{completed.stderr[-3000:]}")
    report = json.loads(completed.stdout.strip().splitlines()[-1])
    loop = report.pop("loop")
    ours, theirs = report["project binary"], report["pythonfmu binary"]
    print(f"\none FMI call from Python through ctypes, LinePlanner in step mode (us; the Python loop "
          f"around each call, {loop:.2f} us, subtracted):")
    print("| call | pythonfmu binary | project binary | pythonfmu / project |")
    print("|---|---|---|---|")
    for call in theirs:
        a, b = theirs[call] - loop, ours[call] - loop
        print(f"| {call} | {a:.2f} | {b:.2f} | {a / b:.1f} |")


def summarize(clocks):
    walls = [c.stamps[-1] - c.stamps[0] for c in clocks]
    costs = np.concatenate([c.costs() for c in clocks])
    return statistics.median(walls), float(np.median(costs)), float(np.percentile(costs, 99))


def main():
    parser = benchmark_parser(__doc__)
    parser.add_argument("--repeats", type=int, default=5, help="(1 with --quick)")
    args = parser.parse_args()
    if args.quick:
        args.repeats = 1
    stop = STOPS["quick" if args.quick else "full"]
    ssp = build_all(args.build_dir, force=False)
    print(f"machine: {platform.node()}, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}; {date.today()}; {args.repeats} repeats, medians")
    with load_system(ssp) as system:
        values = resolve_parameters(system)
        clocks = {name: [] for name in RUNNERS}
        for _ in range(args.repeats):
            for name, runner in RUNNERS.items():  # interleaved, so drifts in machine load hit all
                clocks[name].append(runner(system, values, stop))
        steps = round(stop / STEP)
        timed = {name: {len(clock.costs()) for clock in runs} for name, runs in clocks.items()}
        for name, counts in timed.items():  # a step distribution is only one if every step was timed
            if min(counts) < steps:
                raise SystemExit(f"bench_cosim: {name} timed {min(counts)} steps of {steps}")
        stats = {name: summarize(c) for name, c in clocks.items()}
        fmpy_wall, loop_wall = stats["fmpy simulate_ssp"][0], stats["in-process loop"][0]
        print(f"\ndefault task, {stop:g} s at h = {STEP * 1e3:g} ms ({steps} macro steps)")
        print("| runner | wall (s) | real-time factor | step median (us) | step p99 (us) "
              "| wall / fmpy | wall / in-process |")
        print("|---|---|---|---|---|---|---|")
        for name, (wall, median, p99) in stats.items():
            print(f"| {name} | {wall:.3f} | {stop / wall:.1f} | {median * 1e6:.1f} | {p99 * 1e6:.1f} "
                  f"| {wall / fmpy_wall:.2f} | {wall / loop_wall:.2f} |")
        for name, counts in timed.items():
            if max(counts) > steps:  # fmpy adds h to its time step by step, which falls short of the stop
                print(f"{name} made {max(counts)} steps: it steps while its time is below the stop time")
        master_median, loop_median = stats["project master"][1], stats["in-process loop"][1]
        print(f"step median, project master / in-process loop: {master_median / loop_median:.2f}")
        whole_calls(system, values, stop, args.repeats)
        fmi_call_floor(args.build_dir, args.quick)

        timings, steps = [], round(stop / STEP)
        for _ in range(args.repeats):
            timing = {}
            clock = StepClock()
            run_system(system, values, stop_time=stop, step=STEP, progress=clock, timing=timing)
            timing["total"] = clock.stamps[-1] - clock.stamps[0]
            timings.append(timing)
        keys = [k for k in timings[0] if k != "total"]
        per_step = {k: statistics.median(t[k] for t in timings) / steps for k in keys}
        total = statistics.median(t["total"] for t in timings) / steps
        print("\nproject master, one macro step (mean over the run, medians of the repeats; with timers):")
        print("| part | us per step | share |")
        print("|---|---|---|")
        for key in keys:
            print(f"| {key} | {per_step[key] * 1e6:.1f} | {per_step[key] / total:.0%} |")
        own = total - sum(per_step.values())
        print(f"| master's own work | {own * 1e6:.1f} | {own / total:.0%} |")
        print(f"| total | {total * 1e6:.1f} | 100% |")

        print("\nproject master, growth with duration and step:")
        print("| stop (s) | h (ms) | steps | wall (s) | us per step |")
        print("|---|---|---|---|---|")
        for longer, step in ((1, 1e-3), (10, 1e-3), (1, 1e-4)):
            walls = []
            for _ in range(max(1, args.repeats // 2)):
                clock = run_master(system, values, stop * longer, step)
                walls.append(clock.stamps[-1] - clock.stamps[0])
            wall, n = statistics.median(walls), round(stop * longer / step)
            print(f"| {stop * longer:g} | {step * 1e3:g} | {n} | {wall:.3f} | {wall / n * 1e6:.1f} |")
    plant_settings(args.build_dir / "fmus" / "PhantomPlant.fmu", stop / 2.0)


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
