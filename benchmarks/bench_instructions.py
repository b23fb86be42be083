"""Instructions per macro step of the default loop: one plain C program against the Python-free FMUs (FMI 2.0, 3.0).

    python benchmarks/bench_instructions.py [--quick] [--build-dir build]

(1) Instruction counts with valgrind's callgrind (a noisy, shared machine cannot disturb them),
counted only inside the loop: the plain C program (plain_loop.c: the FMUs' own generated
phantom_fkine, phantom_pid_outputs, phantom_advance_integral and phantom_rk4_substep from their
sources/, called as plant.c and controller.c call them, the planner inline) inside its
run_steps; the FMUs inside their fmi2*/fmi3* functions, driven by a C host making one get and
one set per connection (tests/native_host/host.c for FMI 2.0: 18 scalar connections; fmi3_host.c
for FMI 3.0: the same 18 as 6 arrays, one call each). Each count is the difference of a run of
1200 steps and one of 200, over 1000, so instantiation and the rest of the set-up drop out.
The shipped binaries are linked with -s (no symbol table): the per-function tables come from
copies built from the same sources/ with the same compiler and flags but -s, whose loop totals
are printed beside the shipped ones. The plain program must end on the FMUs' final q to the bit.
(2) `phantom-cosim tune --ssp PhantomCosimNative.ssp --workers 0 --max-evaluations 150` (wall
time of the command) against the plain program doing the same model steps (the evaluations
tune.json reports x the 3 tuning trajectories x their steps), timed inside the program, -O2.
(3) One tuning run in this process, its phases: the set-up (the system from the cache, the case's
parameters, the kept instances reset and initialized), the steps, the metrics (medians).
(4) The same tuning on 2 local Dask workers beside the serial one; the cluster's start and close
timed apart; 300 tuning runs in one map, serially and on the 2 workers (skipped on one core).
"""

from __future__ import annotations

import json
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile
from collections import defaultdict
from datetime import date
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent / "tests"
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(TESTS))

from bench_native import host_binary  # noqa: E402
from options import benchmark_parser, run_benchmark  # noqa: E402

from phantom_cosim.app.tune import DEFAULT_TUNING, GAIN_NAMES, TUNING_SPEED, stop_time_of, system_gains  # noqa: E402
from phantom_cosim.compiler import compile_library  # noqa: E402
from phantom_cosim.fmu.build import FMI3_SSP_NAME, NATIVE_SSP_NAME, build_all  # noqa: E402
from phantom_cosim.fmu.native.build import C_FLAGS, LIBRARIES  # noqa: E402
from phantom_cosim.fmu.platforms import SPEED_FLAGS, available_platforms  # noqa: E402
from phantom_cosim.master.parameters import resolve_parameters  # noqa: E402
from phantom_cosim.master.ssp import load_system  # noqa: E402
from test_native_host import write_config  # noqa: E402

STEP = 1e-3
COUNTED_STEPS = (200, 1200)  # the per-step count is the difference over 1000 steps
QUICK_COUNTED_STEPS = (5, 15)
TUNE_EVALUATIONS = 150
QUICK_TUNE_EVALUATIONS = 1  # the fewest tune accepts
PHASE_RUNS = 150
QUICK_PHASE_RUNS = 3
DASK_WORKERS = 2
MAP_RUNS = 300
QUICK_MAP_RUNS = 4
SPIN_COUNT = 3_000_000  # about 0.3 s of a process's work
# What the plain program calls: a generated function renamed or gone fails its build, loudly.
GENERATED = ("phantom_fkine", "phantom_pid_outputs", "phantom_advance_integral", "phantom_rk4_substep")
FLAVOURS = {"FMI 2.0": ("fmi2", "native", "linux64", NATIVE_SSP_NAME),
            "FMI 3.0": ("fmi3", "fmi3", "x86_64-linux", FMI3_SSP_NAME)}


class BenchmarkError(RuntimeError):
    pass


def run(command: list, **kwargs) -> subprocess.CompletedProcess:
    completed = subprocess.run([str(part) for part in command], capture_output=True, text=True, **kwargs)
    if completed.returncode != 0:
        raise BenchmarkError(f"{Path(str(command[0])).name} failed (exit {completed.returncode}): "
                             f"{(completed.stderr or completed.stdout).strip()[-2000:]}")
    return completed


def fmu_toolchain():
    """The compiler and flags the shipped linux64 binaries were built with."""
    platforms, _ = available_platforms()
    linux = next((p for p in platforms if p.name == "linux64"), None)
    if linux is None:
        raise BenchmarkError("no linux64 toolchain: the FMUs' compiler is needed to build their sources/")
    return linux.toolchains[0]


def unstripped_copy(unzipped: Path, binary: Path, toolchain) -> Path:
    """The FMU's binary rebuilt from its sources/ as the build compiles it, but without -s (the
    loop's totals are printed beside the shipped binaries')."""
    sources = unzipped / "sources"
    target = binary.with_name(f"unstripped-{binary.name}")
    compile_library(sorted(sources.glob("*.c")), target, [*toolchain.flags, *C_FLAGS, f"-I{sources}"],
                    list(LIBRARIES["linux64"]), f"the unstripped copy of {binary.name}", list(toolchain.compiler))
    return target


def build_plain_loop(plant_sources: Path, work: Path, toolchain) -> Path:
    header = (plant_sources / "phantom_equations.h").read_text()
    missing = [name for name in GENERATED if not re.search(rf"\b{name}\(", header)]
    if missing:
        raise BenchmarkError(f"the FMU's sources/phantom_equations.h declares no {', '.join(missing)}: "
                             "plain_loop.c must follow the generated code")
    binary = work / "plain_loop"
    run([*toolchain.compiler, "-O2", "-Werror=implicit-function-declaration", *SPEED_FLAGS, *C_FLAGS,
         f"-I{plant_sources}", "-o", binary, HERE / "plain_loop.c", plant_sources / "phantom_equations.c", "-lm"])
    return binary


def build_fmi3_host(headers: Path, work: Path) -> Path:
    binary = work / "fmi3_host"
    run(["gcc", "-O2", f"-I{headers}", "-o", binary, HERE / "fmi3_host.c", "-ldl"])
    return binary


def task_parameters(system, values) -> dict[str, dict[str, float]]:
    """component -> every parameter of the task (the .ssp's value, else the FMU's start value)."""
    return {name: {v.name: float(values[name].get(v.name, v.start)) for v in component.variables.values()
                   if v.causality == "parameter"}
            for name, component in system.components.items()}


def write_plain_parameters(parameters: dict, path: Path) -> Path:
    path.write_text("".join(f"{component} {name} {value!r}\n" for component, named in parameters.items()
                            for name, value in named.items()))
    return path


def with_trajectory(parameters: dict, waypoints, speed: float, gains: dict) -> dict:
    """The task's parameters with the planner on ``waypoints`` at ``speed`` and the controller's ``gains``."""
    planner = {name: value for name, value in parameters["planner"].items() if not name.startswith("waypoints[")}
    planner.update({"n_waypoints": float(len(waypoints)), "speed": speed})
    planner.update({f"waypoints[{row},{column}]": float(x) for row, point in enumerate(waypoints, 1)
                    for column, x in enumerate(point, 1)})
    controller = {**parameters["controller"], **{name.split(".", 1)[1]: value for name, value in gains.items()}}
    return {**parameters, "planner": planner, "controller": controller}


def fmi2_config(system, values, fmus: dict, folder: Path, record_q: bool, binaries: dict | None = None) -> Path:
    """tests/native_host's configuration of the FMI 2.0 FMUs (unzipped into ``folder``),
    recording q only (or nothing), with ``binaries`` in place of the shipped ones if given."""
    folder.mkdir()
    config = write_config((system, values), fmus, folder, "file:///")
    q_refs = {str(system.components["plant"].variables[f"q[{i}]"].value_reference) for i in (1, 2, 3)}
    lines = []
    for line in config.read_text().splitlines():
        fields = line.split("\t")
        if fields[0] == "record" and not (record_q and fields[1] == "plant" and fields[2] in q_refs):
            continue
        if fields[0] == "fmu" and binaries:
            fields[2] = str(binaries[fields[1]])
        lines.append("\t".join(fields))
    config.write_text("\n".join(lines) + "\n")
    return config


def fmi3_config(system, values, folders: dict, binaries: dict, path: Path, record_q: bool) -> Path:
    """fmi3_host's configuration: Float64 parameters and connections as whole arrays."""
    lines = []
    for name in system.order:
        component = system.components[name]
        lines.append(f"fmu\t{name}\t{binaries[name]}\t{folders[name] / 'resources'}/\t{component.guid}")
        arrays = defaultdict(dict)  # vr -> element -> value
        for v in component.variables.values():
            if v.causality == "parameter" and v.fmi_type == "Float64":
                arrays[v.value_reference][v.element or 0] = float(values[name].get(v.name, v.start))
        for vr, elements in arrays.items():
            lines.append(f"param\t{name}\t{vr}\t{len(elements)}\t" +
                         "\t".join(repr(elements[i]) for i in range(len(elements))))
    links = {}
    for c in system.connections:
        start = system.components[c.start_component].variables[c.start_variable]
        end = system.components[c.end_component].variables[c.end_variable]
        if start.element != end.element:
            raise BenchmarkError(f"{c.start_variable} -> {c.end_variable}: arrays connected out of order")
        links[(c.start_component, start.value_reference, c.end_component, end.value_reference)] = start.array_size
    lines += [f"connect\t{a}\t{avr}\t{b}\t{bvr}\t{n}" for (a, avr, b, bvr), n in links.items()]
    if record_q:
        lines.append(f"record\tplant\t{system.components['plant'].variables['q[1]'].value_reference}\t3")
    path.write_text("\n".join(lines) + "\n")
    return path


def callgrind(command: list, toggle: str, out: Path) -> Path:
    run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--collect-atstart=no",
         f"--toggle-collect={toggle}", *command])
    return out


def totals(profile: Path) -> int:
    match = re.search(r"^(?:summary|totals):\s*(\d+)", profile.read_text(), re.MULTILINE)
    if not match:
        raise BenchmarkError(f"{profile}: no instruction total")
    return int(match.group(1))


# callgrind's compressed names: "(12) name" the first time, "(12)" after; the files share one table.
NAME_TABLES = {"ob": "ob", "cob": "ob", "fl": "fl", "fi": "fl", "fe": "fl", "cfi": "fl", "cfl": "fl", "fn": "fn",
               "cfn": "fn"}


def function_costs(profile: Path) -> tuple[dict, dict]:
    """(object, function) -> instructions of its own, and -> inclusive of its callees', read from
    callgrind's output (callgrind_annotate merges the three FMUs' functions of the same name)."""
    tables = {"ob": {}, "fl": {}, "fn": {}}

    def name(kind: str, text: str) -> str:
        match = re.match(r"\((\d+)\)(?: (.*))?$", text)
        if not match:
            return text
        table = tables[NAME_TABLES[kind]]
        if match.group(2) is not None:
            table[match.group(1)] = match.group(2)
        return table[match.group(1)]

    own, inclusive = defaultdict(int), defaultdict(int)
    obj = function = None
    in_call = False
    for line in profile.read_text().splitlines():
        key, equals, value = line.partition("=")
        if equals and key in NAME_TABLES:
            named = name(key, value)
            if key == "ob":
                obj = named
            elif key == "fn":
                function = (obj, named)
        elif line.startswith("calls="):
            in_call = True
        elif line[:1] in "0123456789+-*" and line:
            fields = line.split()
            cost = int(fields[1]) if len(fields) > 1 else 0
            inclusive[function] += cost
            if in_call:  # the line after calls=: the calls' inclusive cost
                in_call = False
            else:
                own[function] += cost
    return own, inclusive


def per_step(short: dict, long: dict, steps: int) -> dict:
    return {key: (long.get(key, 0) - short.get(key, 0)) / steps for key in set(short) | set(long)}


def measure(command_of, toggle: str, counted: tuple[int, int], work: Path, label: str, tables: bool):
    """Instructions per macro step inside the toggled functions (and per function, if ``tables``)."""
    profiles = [callgrind(command_of(steps), toggle, work / f"callgrind-{label}-{steps}") for steps in counted]
    steps = counted[1] - counted[0]
    total = (totals(profiles[1]) - totals(profiles[0])) / steps
    if total <= 0:
        raise BenchmarkError(f"{label}: no instructions counted inside {toggle}: are the functions still named so?")
    if not tables:
        return total, None, None
    (short_own, short_inclusive), (long_own, long_inclusive) = (function_costs(p) for p in profiles)
    return total, per_step(short_inclusive, long_inclusive, steps), per_step(short_own, long_own, steps)


def print_function_tables(flavour: str, prefix: str, models: dict, inclusive: dict, exclusive: dict,
                          calls: dict) -> None:
    """``models``: component -> model identifier (the binary's name)."""
    fmi = sorted({function for (_, function), count in inclusive.items() if function.startswith(prefix) and count > 0})
    if not fmi:
        raise BenchmarkError(f"{flavour}: callgrind counted no {prefix}* function in the loop")
    print(f"\n{flavour} per FMI function, inclusive instructions per macro step (the unstripped copies):")
    print("| function | calls per step | " + " | ".join(models) + " | all three | per call |")
    print("|---|---" + "|---" * len(models) + "|---|---|")
    for function in fmi:
        cells = [sum(count for (obj, name), count in inclusive.items()
                     if name == function and f"/{component}/binaries/" in obj) for component in models]
        count = calls.get(function)
        per_call = f"{sum(cells) / count:,.0f}" if count else "-"
        print(f"| {function} | {count or '-'} | " + " | ".join(f"{c:,.0f}" for c in cells) +
              f" | {sum(cells):,.0f} | {per_call} |")
    inside = defaultdict(float)  # the FMUs' own functions under the FMI ones, inclusive
    for (obj, function), count in inclusive.items():
        if any(f"/{component}/binaries/" in obj for component in models) and not function.startswith(prefix):
            inside[function] += count
    own = defaultdict(float)  # every function, libc's and libm's too, its own instructions
    for (_, function), count in exclusive.items():
        own[function] += count
    for title, counts in (("the FMUs' functions under the FMI ones, inclusive", inside),
                          ("every function, its own instructions only (libc's, libm's too)", own)):
        top = sorted(((count, function) for function, count in counts.items() if count > 0), reverse=True)[:10]
        print(f"\n{flavour}, the 10 most instructions per macro step, all three FMUs: {title}")
        print("| function | instructions per step |")
        print("|---|---|")
        for count, function in top:
            print(f"| {function} | {count:,.0f} |")


def loop_calls(system, prefix: str) -> dict[str, int]:
    """The host's FMI calls per macro step: a get and a set per connection (per array of them for
    FMI 3.0), a doStep per FMU."""
    if prefix == "fmi2":
        connections = len(system.connections)
        return {"fmi2GetReal": connections, "fmi2SetReal": connections, "fmi2DoStep": len(system.order)}
    arrays = {(c.start_component, system.components[c.start_component].variables[c.start_variable].value_reference)
              for c in system.connections}
    return {"fmi3GetFloat64": len(arrays), "fmi3SetFloat64": len(arrays), "fmi3DoStep": len(system.order)}


def flavour_commands(flavour: str, args, work: Path, toolchain, hosts: dict, check_steps: int):
    """For one flavour: the host's command for n steps on the shipped binaries and on the
    unstripped copies, the final q after ``check_steps``, the calls per step, component -> model."""
    prefix, folder_name, platform_folder, ssp_name = FLAVOURS[flavour]
    host = hosts[flavour]
    with load_system(args.build_dir / ssp_name) as system:
        values = resolve_parameters(system)
        models = {name: system.components[name].model_identifier for name in system.order}
        fmus = {name: args.build_dir / folder_name / f"{model}.fmu" for name, model in models.items()}
        if prefix == "fmi2":
            shipped_config = fmi2_config(system, values, fmus, work / f"{prefix}-shipped", False)
            folders = {name: work / f"{prefix}-shipped" / name for name in models}
        else:
            folders = {name: work / f"{prefix}-shipped" / name for name in models}
            for name, fmu in fmus.items():
                with zipfile.ZipFile(fmu) as archive:
                    archive.extractall(folders[name])
        shipped = {name: folders[name] / "binaries" / platform_folder / f"{model}.so" for name, model in models.items()}
        unstripped = {name: unstripped_copy(folders[name], binary, toolchain) for name, binary in shipped.items()}
        if prefix == "fmi2":
            unstripped_config = fmi2_config(system, values, fmus, work / f"{prefix}-unstripped", False, unstripped)
            q_config = fmi2_config(system, values, fmus, work / f"{prefix}-q", True)
            final_q = [float(x) for x in run([host, q_config, check_steps, repr(STEP), "integer", "in-order"])
                       .stdout.splitlines()[-1].split()[1:]]

            def command(config):
                return lambda n: [host, config, n, repr(STEP), "integer", "in-order"]
        else:
            shipped_config = fmi3_config(system, values, folders, shipped, work / f"{prefix}-shipped.cfg", False)
            unstripped_config = fmi3_config(system, values, folders, unstripped, work / f"{prefix}-unstripped.cfg",
                                            False)
            q_config = fmi3_config(system, values, folders, shipped, work / f"{prefix}-q.cfg", True)
            final_q = [float(x) for x in run([host, q_config, check_steps, repr(STEP)]).stdout.split()[1:]]

            def command(config):
                return lambda n: [host, config, n, repr(STEP)]
        return command(shipped_config), command(unstripped_config), final_q, loop_calls(system, prefix), models


def instruction_counts(args, work: Path, counted: tuple[int, int], toolchain, plain: Path) -> None:
    native = args.build_dir / NATIVE_SSP_NAME
    with load_system(native) as system:
        plain_parameters = write_plain_parameters(task_parameters(system, resolve_parameters(system)),
                                                  work / "plain.txt")
        check_steps = counted[1] if args.quick else round((system.stop_time - system.start_time) / STEP)
    fmi3_headers = work / "fmi3-headers"
    with zipfile.ZipFile(args.build_dir / "fmi3" / "PhantomPlant.fmu") as archive:
        for name in ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"):
            archive.extract(f"sources/{name}", fmi3_headers)
    hosts = {"FMI 2.0": host_binary(work), "FMI 3.0": build_fmi3_host(fmi3_headers / "sources", work)}
    flavours = {flavour: flavour_commands(flavour, args, work, toolchain, hosts, check_steps) for flavour in FLAVOURS}

    final_q = {"plain C": [float(x) for x in run([plain, plain_parameters, check_steps, 1]).stdout.split()[1:4]]}
    final_q.update({flavour: parts[2] for flavour, parts in flavours.items()})
    print(f"\nfinal q (rad) after {check_steps} steps of the default task:")
    for label, q in final_q.items():
        print(f"| {label} | " + " | ".join(f"{x!r}" for x in q) + " |")
    for flavour in FLAVOURS:
        if final_q[flavour] != final_q["plain C"]:
            difference = max(abs(a - b) for a, b in zip(final_q[flavour], final_q["plain C"]))
            raise BenchmarkError(f"the plain C program's final q differs from the {flavour} FMUs' by {difference:.3g} "
                                 "rad: it no longer computes what the FMUs compute (plain_loop.c against plant.c, "
                                 "controller.c, planner.c)")
    print("the plain C program's q equals both flavours' to the bit")

    plain_total, _, _ = measure(lambda n: [plain, plain_parameters, n, 1], "run_steps", counted, work, "plain", False)
    shipped, tables = {}, {}
    for flavour, (shipped_command, unstripped_command, *_) in flavours.items():
        prefix = FLAVOURS[flavour][0]
        shipped[flavour], _, _ = measure(shipped_command, f"{prefix}*", counted, work, f"{prefix}-shipped", False)
        tables[flavour] = measure(unstripped_command, f"{prefix}*", counted, work, f"{prefix}-unstripped", True)
    steps = counted[1] - counted[0]
    print(f"\ninstructions per 1 ms macro step (callgrind: the runs of {counted[1]} and {counted[0]} steps, "
          f"difference / {steps}):")
    print("| loop | counted inside | shipped binaries | unstripped copies | / plain C |")
    print("|---|---|---|---|---|")
    print(f"| plain C | run_steps | {plain_total:,.0f} | - | 1.00 |")
    for flavour, (*_, calls, _) in flavours.items():
        prefix = FLAVOURS[flavour][0]
        described = ", ".join(f"{count} {function}" for function, count in calls.items())
        print(f"| {flavour} FMUs | {prefix}* ({described} per step) | {shipped[flavour]:,.0f} | "
              f"{tables[flavour][0]:,.0f} | {shipped[flavour] / plain_total:.2f} |")
    for flavour, (*_, calls, models) in flavours.items():
        print_function_tables(flavour, FLAVOURS[flavour][0], models, tables[flavour][1], tables[flavour][2], calls)


def timed_tune(native: Path, evaluations: int, workers: int, out: Path) -> tuple[float, float, int]:
    """`phantom-cosim tune` on ``workers`` (0: serially): its wall time, the search time it prints and
    the evaluations tune.json reports."""
    command = [sys.executable, "-m", "phantom_cosim", "tune", "--ssp", native, "--workers", workers,
               "--max-evaluations", evaluations, "--out", out]
    start = time.perf_counter()
    printed = run(command).stdout
    wall = time.perf_counter() - start
    search = re.search(r"^search: \d+ evaluations .* in ([0-9.]+) s$", printed, re.MULTILINE)
    if search is None:
        raise BenchmarkError(f"tune printed no 'search: ... in ... s' line:\n{printed}")
    return wall, float(search.group(1)), json.loads((out / "tune.json").read_text())["evaluations"]


def run_phases(native: Path, runs: int) -> dict[str, float]:
    """Median seconds per tuning run of a worker's phases, its instances kept from the runs before:
    set-up (the system from the cache, the case's parameters checked, the instances reset,
    given them and initialized), the steps (native calls of the step plan) and the metrics."""
    from phantom_cosim.app.metrics import compute_metrics
    from phantom_cosim.app.runs import RUN_POOL, case_values
    from phantom_cosim.app.tune import _case
    from phantom_cosim.master.execution import Execution
    from phantom_cosim.master.observers import MemoryRecorder

    stop = stop_time_of(DEFAULT_TUNING, TUNING_SPEED)
    gains = system_gains(native)
    phases = defaultdict(list)
    for index in range(runs + len(DEFAULT_TUNING)):  # the first of each trajectory warms the pool
        case = _case(gains * (1.0 + 0.01 * index), DEFAULT_TUNING[index % len(DEFAULT_TUNING)], TUNING_SPEED)
        start = time.perf_counter()
        system = load_system(native)
        execution = Execution(system, case_values(system, case), pool=RUN_POOL)
        recorder = execution.add_observer(MemoryRecorder())
        execution.initialize()
        initialized = time.perf_counter()
        execution.simulate_until(stop)
        stepped = time.perf_counter()
        execution.close()
        compute_metrics(recorder.result())
        if index >= len(DEFAULT_TUNING):
            phases["set-up"].append(initialized - start)
            phases["steps"].append(stepped - initialized)
            phases["metrics"].append(time.perf_counter() - stepped)
    return {phase: statistics.median(seconds) for phase, seconds in phases.items()}


def one_map(native: Path, runs: int, workers: int) -> dict[str, float]:
    """``runs`` tuning runs (of other gains each) in one map of an Executor of ``workers`` (0:
    serially), as a sweep or a large CMA-ES generation sends them: the seconds to start the
    executor (a local Dask cluster), to run the map and to close it."""
    from phantom_cosim.app.runs import Executor
    from phantom_cosim.app.tune import _case

    gains = system_gains(native)
    cases = {index: _case(gains * (1.0 + 0.001 * index), DEFAULT_TUNING[index % len(DEFAULT_TUNING)], TUNING_SPEED)
             for index in range(runs)}
    start = time.perf_counter()
    executor = Executor(workers)
    started = time.perf_counter()
    dict(executor.map(native, cases, stop_time_of(DEFAULT_TUNING, TUNING_SPEED), None))
    mapped = time.perf_counter()
    executor.close()
    return {"start": started - start, "map": mapped - started, "close": time.perf_counter() - mapped}


def spin() -> None:
    """A fixed piece of CPU work in pure Python, for processes that share nothing."""
    sum(i * i for i in range(SPIN_COUNT))


def parallel_capacity(processes: int) -> float:
    """The CPU this machine gives ``processes`` processes at once, in units of what it gives one:
    the work they do together per second over one's alone (2 on two free cores, less when other
    jobs share them)."""
    import multiprocessing

    context = multiprocessing.get_context("fork")  # nothing imported again: only the work is timed
    alone = context.Process(target=spin)
    start = time.perf_counter()
    alone.start()
    alone.join()
    one = time.perf_counter() - start
    together = [context.Process(target=spin) for _ in range(processes)]
    start = time.perf_counter()
    for process in together:
        process.start()
    for process in together:
        process.join()
    return processes * one / (time.perf_counter() - start)


def tuning_ratio(args, work: Path, plain: Path) -> None:
    from phantom_cosim.app.local_cluster import local_cores

    native = args.build_dir / NATIVE_SSP_NAME
    evaluations = QUICK_TUNE_EVALUATIONS if args.quick else TUNE_EVALUATIONS
    tune_wall, search_wall, evaluated = timed_tune(native, evaluations, 0, work / "tune")
    with load_system(native) as system:
        parameters = task_parameters(system, resolve_parameters(system))
        if system.step != STEP:
            raise BenchmarkError(f"{native}: the step is {system.step} s; plain_loop.c steps {STEP} s")
    steps = round(stop_time_of(DEFAULT_TUNING, TUNING_SPEED) / STEP)
    gains = dict(zip(GAIN_NAMES, map(float, system_gains(native))))
    plain_seconds = 0.0
    for index, waypoints in enumerate(DEFAULT_TUNING):
        path = write_plain_parameters(with_trajectory(parameters, waypoints, TUNING_SPEED, gains),
                                      work / f"tuning-{index}.txt")
        plain_seconds += float(run([plain, path, steps, evaluated]).stdout.split("seconds")[1])
    shown = f"phantom-cosim tune --ssp {native} --workers 0 --max-evaluations {evaluations}"
    print(f"\ntuning: `{shown}` (the command's wall time, start-up included), against the plain C program doing "
          f"{evaluated} evaluations x {len(DEFAULT_TUNING)} trajectories x {steps} steps (-O2, timed inside):")
    print("| | seconds |")
    print("|---|---|")
    print(f"| phantom-cosim tune | {tune_wall:.2f} |")
    print(f"| its search (the line `search: ... in ... s` it prints) | {search_wall:.2f} |")
    print(f"| plain C, the same model steps | {plain_seconds:.3f} |")
    print(f"tune / plain C: {tune_wall / plain_seconds:.1f}; its search / plain C: {search_wall / plain_seconds:.1f} "
          f"(the rest, {tune_wall - search_wall:.2f} s: Python's start, the checks before the search, the held-out "
          "runs and the plots)")
    runs = QUICK_PHASE_RUNS if args.quick else PHASE_RUNS
    phases = run_phases(native, runs)
    print(f"\none tuning run in this process, its instances kept from the runs before (median of {runs}; the plain "
          f"C program: {plain_seconds / (evaluated * len(DEFAULT_TUNING)) * 1e3:.3f} ms a run):")
    print("| phase | ms |")
    print("|---|---|")
    for phase, seconds in phases.items():
        print(f"| {phase} | {seconds * 1e3:.3f} |")
    print(f"| whole run | {sum(phases.values()) * 1e3:.3f} |")
    workers = min(DASK_WORKERS, local_cores())
    if workers < 2:
        print(f"\ntuning on Dask: skipped: {local_cores()} core here, and a cluster is for two at least")
        return
    dask_wall, dask_search, _ = timed_tune(native, evaluations, workers, work / "tune-dask")
    map_runs = QUICK_MAP_RUNS if args.quick else MAP_RUNS
    serial_map, dask_map = one_map(native, map_runs, 0), one_map(native, map_runs, workers)
    print(f"\nthe same tuning on {workers} local Dask workers (--workers {workers}; its batches sized as always), "
          "beside the serial one:")
    print(f"| | --workers 0 (s) | --workers {workers} (s) |")
    print("|---|---|---|")
    print(f"| phantom-cosim tune | {tune_wall:.2f} | {dask_wall:.2f} |")
    print(f"| its search | {search_wall:.2f} | {dask_search:.2f} |")
    print(f"| a local cluster's start, its close (timed apart) | - | {dask_map['start']:.2f}, "
          f"{dask_map['close']:.2f} |")
    print(f"| {map_runs} tuning runs in one map (a sweep's, or a large CMA-ES generation's), start and close "
          f"apart | {serial_map['map']:.2f} | {dask_map['map']:.2f} |")
    print(f"Dask / serial: the command {dask_wall / tune_wall:.2f}, its search {dask_search / search_wall:.2f}; "
          f"meanwhile {workers} processes at once got {parallel_capacity(workers):.2f} times the CPU of one alone")


def main() -> int:
    args = benchmark_parser(__doc__).parse_args()
    if shutil.which("gcc") is None:
        print("bench_instructions: skipped: gcc is not installed (the hosts are built with it)")
        return 0
    build_all(args.build_dir, force=False)
    print(f"machine: {platform.node()}, {platform.processor() or platform.machine()}, Python "
          f"{platform.python_version()}; {date.today()}{'; QUICK: tiny sizes, the figures mean nothing' * args.quick}",
          flush=True)
    try:
        toolchain = fmu_toolchain()
        with tempfile.TemporaryDirectory(prefix="bench_instructions_") as work:
            work = Path(work)
            with zipfile.ZipFile(args.build_dir / "native" / "PhantomPlant.fmu") as archive:
                archive.extractall(work / "plant-sources", [n for n in archive.namelist() if n.startswith("sources/")])
            plain = build_plain_loop(work / "plant-sources" / "sources", work, toolchain)
            if shutil.which("valgrind"):
                instruction_counts(args, work, QUICK_COUNTED_STEPS if args.quick else COUNTED_STEPS, toolchain, plain)
            else:
                print("\ninstruction counts: skipped: valgrind is not installed (apt-get install valgrind)")
            tuning_ratio(args, work, plain)
    except BenchmarkError as error:
        print(f"bench_instructions: error: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(run_benchmark(main))
