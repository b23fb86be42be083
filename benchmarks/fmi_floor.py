"""Cost of single FMI calls into the same LinePlanner slave through two binaries, side by side.

    python benchmarks/fmi_floor.py PYTHONFMU_BUILT.fmu PROJECT_BUILT.fmu [--quick]

Both FMUs run the project's LinePlanner class; one has pythonfmu 0.7.0's own binary (every
call goes into Python), the other the project's (Real, Integer and Boolean outputs read in
place in step mode). Calls are made through ctypes without argument conversion, as the
master makes them, in interleaved rounds; prints one JSON line of median microseconds per
call (--quick: a tenth of the calls). Run by bench_cosim.py in a child process: pythonfmu's
binary may abort at exit, so this ends with os._exit.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import statistics
import time

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from options import QUICK_HELP

from phantom_cosim.cache import unpacked
from phantom_cosim.master.instances import FmiFunctions

ROUNDS = 7
CALLS = {"full": 2000, "quick": 200}  # of each kind in a round


def started(path: str, name: str):
    description = read_model_description(path)
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=str(unpacked(path)),
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    by_name = {v.name: v.valueReference for v in description.modelVariables}
    return fmu, by_name


def calls(fmu, by_name) -> dict:
    """name -> a function making that one FMI call."""
    functions = FmiFunctions(fmu, "2.0", "planner", None)
    component = functions.component
    reals = [by_name[f"{v}[{i}]"] for v in ("p_ref", "v_ref") for i in (1, 2, 3)]
    real_vrs = (ctypes.c_uint * 6)(*reals)
    real_values = (ctypes.c_double * 6)()
    integer_vrs = (ctypes.c_uint * 1)(by_name["segment"])
    integer_values = (ctypes.c_int * 1)()
    get_real, get_integer = functions["fmi2GetReal"], functions["fmi2GetInteger"]
    do_step = functions["fmi2DoStep"]
    none, six, one = ctypes.c_size_t(0), ctypes.c_size_t(6), ctypes.c_size_t(1)
    clock = [0.0]

    def step():
        do_step(component, clock[0], 1e-3, 1)
        clock[0] += 1e-3
    return {
        "empty fmi2GetReal (nvr = 0)": lambda: get_real(component, real_vrs, none, real_values),
        "fmi2GetReal, 6 outputs": lambda: get_real(component, real_vrs, six, real_values),
        "fmi2GetInteger, 1 output": lambda: get_integer(component, integer_vrs, one, integer_values),
        "fmi2DoStep (the planner's model work included)": step,
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pythonfmu_fmu", help="the LinePlanner FMU with pythonfmu's own binary")
    parser.add_argument("project_fmu", help="the LinePlanner FMU with the project's binary")
    parser.add_argument("--quick", action="store_true", help=QUICK_HELP)
    args = parser.parse_args()
    calls_per_round = CALLS["quick" if args.quick else "full"]
    binaries = {"pythonfmu binary": started(args.pythonfmu_fmu, "pythonfmu"),
                "project binary": started(args.project_fmu, "project")}
    workloads = {label: calls(*started_fmu) for label, started_fmu in binaries.items()}
    samples = {label: {call: [] for call in workload} for label, workload in workloads.items()}
    for _ in range(ROUNDS):
        for label, workload in workloads.items():
            for call, function in workload.items():
                begin = time.perf_counter()
                for _ in range(calls_per_round):
                    function()
                samples[label][call].append((time.perf_counter() - begin) / calls_per_round * 1e6)
    nothing = []
    for _ in range(ROUNDS):  # the Python loop and lambda around each call, to subtract
        begin = time.perf_counter()
        for _ in range(calls_per_round):
            (lambda: None)()
        nothing.append((time.perf_counter() - begin) / calls_per_round * 1e6)
    report = {label: {call: statistics.median(values) for call, values in by_call.items()}
              for label, by_call in samples.items()}
    report["loop"] = statistics.median(nothing)
    print(json.dumps(report), flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
