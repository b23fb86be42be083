"""The Python-free FMUs against their pythonfmu twins, and on their own: what they need of the
machine, their sources rebuilt elsewhere, and the closed loop.

The twins share the interface (modelDescription.xml) and the model: the C of the one is traced
from the Python of the other. So each block is driven by both through thousands of random inputs
from random states and parameters, and compared after every step.
"""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import lief
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from phantom_cosim.app.metrics import compute_metrics
from phantom_cosim.app.scenario import waypoint_parameters
from phantom_cosim.app.tune import DEFAULT_VALIDATION, TUNING_SPEED
from phantom_cosim.compiler import WARNINGS
from phantom_cosim.master.run import simulate
from phantom_cosim.master.single_fmu import SingleFmu
from phantom_cosim.model import ROBOT_PARAMETERS, JointLimits, PhantomRobot

CASES, STEPS = 12, 150
# The Python model's every operation is one C statement in the same order, so the plant and the
# planner give the same bits; the controller's numpy 3x3 products (BLAS may
# sum in another order) differ by a few units in the last place: within 1.8e-13 relative.
RELATIVE = {"plant": 0.0, "planner": 0.0, "controller": 1.8e-13}


def relative_difference(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = np.maximum(np.abs(a), np.abs(b))
    return float(np.max(np.where(a == b, 0.0, np.abs(a - b) / np.where(scale > 0, scale, 1.0))))


def twins(python, native, values, start_time=0.0):
    return (SingleFmu(python, values, start_time, instance_name="python"),
            SingleFmu(native, values, start_time, instance_name="native"))


def plant_case(rng):
    limits = JointLimits()
    q = rng.uniform(np.array(limits.q_min) * 0.8, np.array(limits.q_max) * 0.8)
    values = {f"q_start[{i + 1}]": q[i] for i in range(3)}
    values |= {f"qd_start[{i + 1}]": v for i, v in enumerate(rng.uniform(-2, 2, 3))}
    values |= {name: default * rng.uniform(0.8, 1.2) for name, (default, _, _) in ROBOT_PARAMETERS.items()}
    values["max_substep"] = rng.uniform(2e-4, 1e-3)
    values["saturate_torque"] = bool(rng.integers(2))
    return values


@pytest.mark.parametrize("component", ["plant", "controller", "planner"])
def test_each_native_block_computes_what_its_python_twin_computes(fmus, native_fmus, component):
    rng = np.random.default_rng(21)
    worst, compared = 0.0, 0
    for _ in range(CASES):
        if component == "plant":
            values = plant_case(rng)
            outputs = ("q", "qd", "p")
        elif component == "controller":
            values = {name: ROBOT_PARAMETERS[name][0] * rng.uniform(0.8, 1.2)
                      for name in ("l1", "l2", "l3", "l5", "l6", "ma", "mc", "mbe", "mdf", "g")}
            values["gravity_compensation"] = bool(rng.integers(2))
            outputs = ("F", "tau")
        else:
            n = int(rng.integers(2, 17))
            values = {"n_waypoints": n, "speed": rng.uniform(0.02, 0.5)}
            values |= {f"waypoints[{i + 1},{j + 1}]": rng.uniform(-0.1, 0.1) for i in range(n) for j in range(3)}
            outputs = ("p_ref", "v_ref")
        start = float(rng.uniform(-1, 1))
        pair = twins(fmus[component], native_fmus[component], values, start)
        t = start
        for _ in range(STEPS):
            h = float(rng.uniform(2e-4, 3e-3)) if component != "planner" else float(rng.uniform(1e-3, 0.05))
            if component == "plant":
                tau = rng.uniform(-0.3, 0.3, 3)
                for fmu in pair:
                    fmu.set_vector("tau", tau)
            elif component == "controller":
                inputs = {"p_ref": rng.uniform(-0.1, 0.1, 3), "v_ref": rng.uniform(-0.2, 0.2, 3),
                          "p": rng.uniform(-0.1, 0.1, 3), "q": rng.uniform(-1, 1, 3), "qd": rng.uniform(-2, 2, 3),
                          "Kp": rng.uniform(0, 500, 3), "Ki": rng.uniform(0, 200, 3), "Kd": rng.uniform(0, 20, 3)}
                for fmu in pair:
                    for name, vector in inputs.items():
                        fmu.set_vector(name, vector)
                worst = max(worst, *(relative_difference(*(fmu.get_vector(name) for fmu in pair)) for name in outputs))
                compared += 1
            for fmu in pair:
                fmu.step(t, h)
            t += h
            worst = max(worst, *(relative_difference(*(fmu.get_vector(name) for fmu in pair)) for name in outputs))
            if component == "planner":
                assert pair[0].get("segment") == pair[1].get("segment")
                assert pair[0].get("done") == pair[1].get("done")
            compared += 1
        for fmu in pair:
            fmu.close()
    print(f"{component}: {compared} comparisons, worst relative difference {worst:.3g}")
    assert worst <= RELATIVE[component]


# -- what the binaries need ---------------------------------------------------------------------

LINUX_LIBRARIES = {"libc.so.6", "libm.so.6"}


def binaries(fmu: Path, folder: Path) -> dict[str, Path]:
    """The FMU's binaries unpacked into ``folder``: platform -> file."""
    with zipfile.ZipFile(fmu) as archive:
        names = [name for name in archive.namelist() if name.startswith("binaries/")]
        archive.extractall(folder, names)
    return {Path(name).parent.name: folder / name for name in names}


def test_the_native_binaries_need_the_c_library_and_nothing_of_python(native_fmus, tmp_path):
    for component, fmu in native_fmus.items():
        found = binaries(fmu, tmp_path / component)
        linux = lief.parse(str(found["linux64"]))
        assert set(linux.libraries) <= LINUX_LIBRARIES, (component, linux.libraries)
        imported = [symbol.name for symbol in linux.imported_functions]
        assert imported and not [name for name in imported if name.startswith(("Py", "_Py"))], component
        if "win64" in found:
            libraries = [library.lower() for library in lief.parse(str(found["win64"])).libraries]
            assert all(lib.startswith(("api-ms-win-crt-", "kernel32")) for lib in libraries), libraries
        if "darwin64" in found:
            fat = lief.MachO.parse(str(found["darwin64"]))  # held: its parts die with it
            for thin in fat:
                # The first entry is the library's own install name, not a build folder.
                own, *needed = [library.name for library in thin.libraries]
                assert (own, needed) == (f"@rpath/{fmu.stem}.dylib", ["/usr/lib/libSystem.B.dylib"])


def test_fmpy_finds_no_problem_in_the_native_fmus(native_fmus, fmus):
    for component, fmu in native_fmus.items():
        assert validate_fmu(str(fmu)) == [], component
        native, python = (read_model_description(str(path)) for path in (fmu, fmus[component]))
        assert native.guid != python.guid
        described = [(v.name, v.valueReference, v.causality, v.variability, v.start, v.unit, v.min, v.max,
                      v.description) for v in native.modelVariables]
        # The Python FMU's variables, then the locals Model Exchange adds: states, derivatives.
        assert described[:len(python.modelVariables)] == [
            (v.name, v.valueReference, v.causality, v.variability, v.start, v.unit, v.min, v.max, v.description)
            for v in python.modelVariables]
        added = native.modelVariables[len(python.modelVariables):]
        assert all(v.causality == "local" for v in added), component
        # The outputs' dependencies on inputs are the Python FMU's (Model Exchange adds states).
        inputs = {v.name for v in python.modelVariables if v.causality == "input"}
        assert [(u.variable.name, [d.name for d in u.dependencies or [] if d.name in inputs]) for u in native.outputs] \
            == [(u.variable.name, [d.name for d in u.dependencies or []]) for u in python.outputs]
        assert (native.defaultExperiment.stopTime, native.defaultExperiment.stepSize) == \
               (python.defaultExperiment.stopTime, python.defaultExperiment.stepSize)
        assert native.coSimulation.canSerializeFMUstate and native.coSimulation.canGetAndSetFMUstate


@pytest.mark.slow
def test_fmutool_finds_each_fmu_of_both_flavours_compliant(flavour_fmus):
    """fmu-manipulation-toolbox's checker: the XSDs and FMI 2.0's semantic rules."""
    for component, fmu in flavour_fmus.items():
        completed = subprocess.run([sys.executable, "-c", "import sys; from fmu_manipulation_toolbox.cli.fmutool "
                                    "import fmutool; sys.exit(fmutool())", "-input", str(fmu), "-check"],
                                   capture_output=True, text=True, timeout=300)
        output = completed.stdout + completed.stderr
        assert completed.returncode == 0, output[-3000:]
        assert "This FMU seems to be compliant with FMI-2.0." in output, (component, output[-3000:])
        assert "No semantic error against the FMI-2 standard." in output, (component, output[-3000:])


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")
def test_the_sources_compile_without_a_warning_under_the_static_analyzer(native_fmus, tmp_path):
    for component, fmu in native_fmus.items():
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(tmp_path / component)
        sources = sorted((tmp_path / component / "sources").glob("*.c"))
        completed = subprocess.run(["gcc", "-shared", "-fPIC", "-O2", *WARNINGS, "-Werror", "-fanalyzer",
                                    f"-I{sources[0].parent}", "-o", str(tmp_path / f"{component}.so"),
                                    *map(str, sources), "-lm"], capture_output=True, text=True, timeout=300)
        assert completed.returncode == 0, completed.stderr[-5000:]


def rebuilt(fmu: Path, folder: Path, build) -> Path:
    """``fmu`` unpacked into ``folder`` without its binaries, its linux64 one made by ``build``
    from sources/, and packed again."""
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    shutil.rmtree(folder / "binaries")
    build(folder)
    target = folder.with_suffix(".fmu")
    with zipfile.ZipFile(target, "w") as archive:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                archive.write(path, path.relative_to(folder).as_posix())
    return target


def plain_compiler(folder: Path) -> None:
    description = read_model_description(str(folder))
    target = folder / "binaries" / "linux64" / f"{description.coSimulation.modelIdentifier}.so"
    target.parent.mkdir(parents=True)
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-I{folder / 'sources'}", "-o", str(target),
                    *map(str, sorted((folder / "sources").glob("*.c"))), "-lm"], check=True)


def fmpy_build(folder: Path) -> None:
    from fmpy.build import build_platform_binary

    build_platform_binary(folder)


@pytest.mark.parametrize("build", [
    pytest.param(plain_compiler, marks=pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")),
    pytest.param(fmpy_build, marks=[pytest.mark.slow, pytest.mark.skipif(shutil.which("cmake") is None,
                                                                          reason="fmpy builds with cmake")]),
])
def test_the_sources_rebuilt_from_an_unpacked_fmu_give_the_same_results(native_fmus, tmp_path, build):
    for component, fmu in native_fmus.items():
        again = rebuilt(fmu, tmp_path / component, build)
        identifier = read_model_description(str(fmu)).coSimulation.modelIdentifier
        assert {name: path.name for name, path in binaries(again, tmp_path / f"{component}-check").items()} == \
               {"linux64": f"{identifier}.so"}
        inputs = None
        if component == "controller":
            inputs = np.array([(0.0, 0.01, 0.1), (1.0, 0.02, -0.1)], dtype=[("time", float), ("p_ref[1]", float),
                                                                             ("qd[2]", float)])
        shipped, rebuilt_run = (simulate_fmu(str(path), stop_time=2.5, input=inputs) for path in (fmu, again))
        for name in shipped.dtype.names:  # the same bits (-ffp-contract=off, docs/fmus.md)
            assert np.array_equal(rebuilt_run[name], shipped[name]), (component, name)


def test_the_native_fmus_run_where_no_python_can_be_found(host, native_fmus, native_ssp, tmp_path):
    """The C host with PATH and HOME only, and neither pointing at a Python: the pythonfmu FMUs
    cannot start there, the native ones need nothing."""
    from phantom_cosim.master.parameters import resolve_parameters
    from phantom_cosim.master.ssp import load_system
    from test_native_host import run_host, write_config

    with load_system(native_ssp) as loaded:
        config = write_config((loaded, resolve_parameters(loaded)), native_fmus, tmp_path, "file:///")
    completed, rows = run_host(host, config, 50, env={"PATH": str(tmp_path), "HOME": str(tmp_path)})
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert len(rows) == 52 and "init" in rows  # Initialization Mode, then t = 0 to 50 steps


# -- the closed loop ----------------------------------------------------------------------------

def held_out_task() -> dict:
    return waypoint_parameters(DEFAULT_VALIDATION, TUNING_SPEED, PhantomRobot())


@pytest.mark.parametrize("task", [
    {},
    {"controller.gravity_compensation": True},
    pytest.param("held-out", id="held-out"),
], ids=["default", "gravity-compensation", "held-out"])
def test_the_native_loop_follows_the_python_loop_to_a_nanometre(ssp, native_ssp, task):
    parameters = held_out_task() if task == "held-out" else task
    python, native = (simulate(path, parameters=parameters, stop_time=3.0) for path in (ssp, native_ssp))
    gap = np.abs(native.vector("plant.p") - python.vector("plant.p")).max()
    print(f"largest tip difference over 3 s: {gap:.3g} m")
    assert len(native.time) == len(python.time) == 3001
    assert gap <= 1e-9
    assert np.array_equal(native.vector("planner.p_ref"), python.vector("planner.p_ref"))
    metrics = [compute_metrics(result) for result in (python, native)]
    assert metrics[0]["completion_time_s"] == metrics[1]["completion_time_s"]
    assert np.allclose(metrics[0]["error_mean_m"], metrics[1]["error_mean_m"], rtol=0, atol=1e-12)
