"""The three FMUs in a native C master (not a Python process) with no Python environment set.

The host (``native_host/host.c``) steps the FMUs in the project's Gauss-Seidel order; with the
same parameters it must compute exactly what the project's master computes, from a minimal
environment (no PYTHON* variables, no LD_PRELOAD), for every resource URI form FMI 2.0
allows and every order of freeing the instances.
"""

import re
import shutil
import subprocess
import sys
import urllib.parse
import zipfile
from pathlib import Path

import numpy as np
import pytest

from helpers import MINIMAL_ENVIRONMENT
from phantom_cosim.fmu.binary import C_DIR
from phantom_cosim.model import PhantomRobot

HOST_SOURCE = Path(__file__).parent / "native_host" / "host.c"
VALGRIND = shutil.which("valgrind")
STEP = 1e-3
RECORDED = [("plant", f"p[{i}]") for i in (1, 2, 3)] + [("controller", f"tau[{i}]") for i in (1, 2, 3)] + \
           [("planner", f"p_ref[{i}]") for i in (1, 2, 3)] + [("planner", f"v_ref[{i}]") for i in (1, 2, 3)] + \
           [("plant", f"q[{i}]") for i in (1, 2, 3)]


def uri(folder: Path, form: str) -> str:
    path = urllib.parse.quote(str(folder))
    return {"file:///": f"file://{path}", "file:/": f"file:{path}", "file://localhost/": f"file://localhost{path}"}[form]


def write_config(system, fmus, folder: Path, form: str, params=(), init_params=()) -> Path:
    """Unzip each FMU into ``folder`` and write the host's configuration: FMUs in evaluation
    order, every Real parameter of the .ssp, the connections and the recorded outputs."""
    loaded, values = system
    lines = []
    for name in loaded.order:
        component = loaded.components[name]
        unzipped = folder / name
        with zipfile.ZipFile(fmus[name]) as archive:
            archive.extractall(unzipped)
        binary = unzipped / "binaries" / "linux64" / f"{component.model_identifier}.so"
        lines.append(f"fmu\t{name}\t{binary}\t{uri(unzipped / 'resources', form)}\t{component.guid}")
        for variable, value in values[name].items():
            if component.variables[variable].type == "Real":
                lines.append(f"param\t{name}\t{component.variables[variable].value_reference}\t{float(value)!r}")
    for keyword, settings in (("param", params), ("initparam", init_params)):
        for (name, variable), value in settings:
            lines.append(f"{keyword}\t{name}\t{loaded.components[name].variables[variable].value_reference}\t"
                         f"{float(value)!r}")
    for c in loaded.connections:
        start = loaded.components[c.start_component].variables[c.start_variable].value_reference
        end = loaded.components[c.end_component].variables[c.end_variable].value_reference
        lines.append(f"connect\t{c.start_component}\t{start}\t{c.end_component}\t{end}")
    for name, variable in RECORDED:
        lines.append(f"record\t{name}\t{loaded.components[name].variables[variable].value_reference}")
    config = folder / "host.cfg"
    config.write_text("\n".join(lines) + "\n")
    return config


def run_host(host, config, steps, time_mode="integer", free="in-order", env=None, prefix=(), threads=False):
    completed = subprocess.run([*prefix, str(host), str(config), str(steps), repr(STEP), time_mode, free,
                                *(["threads"] if threads else [])],
                               capture_output=True, text=True, timeout=600, env=env or MINIMAL_ENVIRONMENT)
    rows = {}
    for line in completed.stdout.splitlines():
        label, *numbers = line.split()
        rows[label] = np.array([float(n) for n in numbers])
    return completed, rows


def table(rows):
    """Step rows (time order) as an array (rows, len(RECORDED)), without the init row."""
    return np.array([v for k, v in rows.items() if k != "init"])


@pytest.mark.parametrize("form, folder_name, free", [
    ("file:///", "fmus", "in-order"),
    ("file:/", "fmus", "reverse"),
    ("file://localhost/", "fmus", "never"),
    ("file:///", "unzipped FMUs, ü", "in-order"),   # percent-encoded: a space and a non-ASCII letter
])
def test_native_host_runs_the_loop_with_no_environment_and_matches_the_master(
        host, flavour_system, flavour_fmus, default_run, tmp_path, form, folder_name, free):
    """Either flavour's FMUs in the host match the project's master on the pythonfmu FMUs."""
    folder = tmp_path / folder_name
    folder.mkdir()
    config = write_config(flavour_system, flavour_fmus, folder, form)
    steps = len(default_run.time) - 1
    completed, rows = run_host(host, config, steps, free=free)
    assert completed.returncode == 0, completed.stderr[-3000:]
    native = table(rows)
    assert native.shape == (steps + 1, len(RECORDED))
    ours = np.column_stack([default_run[f"{name}.{variable}"] for name, variable in RECORDED])
    # The master steps by t[k+1] - t[k], which differs from h in the last bits; with that step
    # the host gives the same bits (checked), with h it stays within round-off (3.7e-15 m).
    assert np.abs(native - ours).max() <= 1e-12


def with_second_instance(config: Path, system, name: str) -> Path:
    """The host's configuration plus a second, unconnected instance of component ``name``'s FMU
    (same binary, same resources), whose first output is recorded too."""
    loaded, _ = system
    lines = config.read_text().splitlines()
    fields = next(line for line in lines if line.startswith(f"fmu\t{name}\t")).split("\t")
    fields[1] = f"{name}2"
    first_output = next(v for v in loaded.components[name].variables.values() if v.causality == "output")
    lines[len(loaded.order):len(loaded.order)] = ["\t".join(fields)]
    lines.append(f"record\t{name}2\t{first_output.value_reference}")
    config.write_text("\n".join(lines) + "\n")
    return config


@pytest.mark.slow
@pytest.mark.parametrize("second", [None, "plant"])
def test_fmus_instantiated_at_once_from_threads_run_and_match_the_serial_run_bit_for_bit(
        host, flavour_system, flavour_fmus, tmp_path, second):
    """A process without Python: the FMUs (and, with ``second``, two instances of one FMU) are
    instantiated from threads released together by a barrier, so their binaries race to start
    Python; each instance is then stepped from its own thread."""
    config = write_config(flavour_system, flavour_fmus, tmp_path, "file:///")
    if second:
        config = with_second_instance(config, flavour_system, second)
    steps = 100
    completed, serial = run_host(host, config, steps)
    assert completed.returncode == 0, completed.stderr[-3000:]
    for attempt in range(20):
        completed, threaded = run_host(host, config, steps, threads=True)
        assert completed.returncode == 0, (attempt, completed.returncode, completed.stderr[-3000:])
        assert threaded.keys() == serial.keys()
        assert all(np.array_equal(threaded[k], serial[k]) for k in serial), attempt


def test_time_added_up_as_t_plus_h_gives_the_integer_time_run(host, system, fmus, tmp_path):
    config = write_config(system, fmus, tmp_path, "file:///")
    steps = 2500  # past the trajectory's end at 2.0 s, where t += h arrives 1.1e-13 s early
    _, integer_rows = run_host(host, config, steps, "integer")
    completed, accumulated_rows = run_host(host, config, steps, "accumulate")
    assert completed.returncode == 0, completed.stderr[-3000:]
    times = np.array([float(k) for k in accumulated_rows if k != "init"])
    assert abs(times[2000] - 2.0) > 1e-14  # the host's time really drifts from k h
    gap = np.abs(table(accumulated_rows)[:, :3] - table(integer_rows)[:, :3])
    assert gap.max() <= 1e-9


def test_outputs_read_in_initialization_mode_are_those_of_the_start(host, system, fmus, tmp_path):
    """Non-default waypoints and speed set before Initialization Mode, a non-default q_start
    set during it: what a master reads there is what the FMUs give at t = 0 in step mode."""
    first, second = np.array([-0.03, 0.01, 0.05]), np.array([0.03, 0.02, 0.045])
    speed = 0.08
    waypoints = [(("planner", f"waypoints[{row},{axis + 1}]"), point[axis])
                 for row, point in ((1, first), (2, second)) for axis in range(3)]
    q_start = PhantomRobot().ikine(first) + np.array([0.01, -0.02, 0.015])  # the tip off the first waypoint
    completed, rows = run_host(host, write_config(
        system, fmus, tmp_path, "file:///", params=waypoints + [(("planner", "speed"), speed)],
        init_params=[(("plant", f"q_start[{i + 1}]"), q_start[i]) for i in range(3)]), 1)
    assert completed.returncode == 0, completed.stderr[-3000:]
    init, start = rows["init"], rows["0"]
    index = {key: j for j, key in enumerate(RECORDED)}
    def pick(values, name, vector):
        return values[[index[(name, f"{vector}[{i}]")] for i in (1, 2, 3)]]
    assert np.array_equal(pick(init, "planner", "p_ref"), first)
    direction = (second - first) / np.linalg.norm(second - first)
    assert pick(init, "planner", "v_ref") == pytest.approx(speed * direction, abs=1e-15)
    assert np.array_equal(pick(init, "plant", "q"), q_start)
    np.testing.assert_array_equal(init, start)


def test_controller_torque_read_in_initialization_mode_is_within_the_actuator_limits(
        host, system, fmus, tmp_path):
    completed, rows = run_host(host, write_config(system, fmus, tmp_path, "file:///"), 1)
    assert completed.returncode == 0, completed.stderr[-3000:]
    tau = rows["init"][[RECORDED.index(("controller", f"tau[{i}]")) for i in (1, 2, 3)]]
    assert np.all(np.abs(tau) <= [0.380, 0.320, 0.320])  # the continuous torque limits


@pytest.mark.parametrize("environment, message", [
    ({"PHANTOM_COSIM_LIBPYTHON": "/nonexistent/libpython3.so"},
     "the Python library '/nonexistent/libpython3.so' does not exist"),
    ({"PHANTOM_COSIM_PYTHONHOME": "/nonexistent"}, "the Python home '/nonexistent' has no standard library"),
    ({"PHANTOM_COSIM_LIBPYTHON": "/lib/x86_64-linux-gnu/libm.so.6"}, "is not a Python library"),
])
def test_without_a_usable_python_instantiation_fails_with_a_message(host, system, fmus, tmp_path, environment,
                                                                     message):
    completed, _ = run_host(host, write_config(system, fmus, tmp_path, "file:///"), 1,
                            env={**MINIMAL_ENVIRONMENT, **environment})
    assert completed.returncode == 4, completed.stderr[-3000:]  # fmi2Instantiate returned NULL, no crash
    assert message in completed.stderr
    assert "PHANTOM_COSIM_LIBPYTHON" in completed.stderr and "resources/python.txt" in completed.stderr


def test_a_python_older_than_3_10_is_named_with_its_version(host, system, fmus, tmp_path):
    """Known by its file name before it is loaded (the bundled code needs 3.10)."""
    library = tmp_path / "libpython3.9.so.1.0"
    library.write_bytes(b"")
    completed, _ = run_host(host, write_config(system, fmus, tmp_path, "file:///"), 1,
                            env={**MINIMAL_ENVIRONMENT, "PHANTOM_COSIM_LIBPYTHON": str(library)})
    assert completed.returncode == 4, completed.stderr[-3000:]
    assert f"'{library}' is Python 3.9; the FMU runs in Python 3.10 to 3.13" in completed.stderr


def test_a_library_without_pythons_none_object_is_named_in_words(host, system, fmus, tmp_path):
    """Every function the binary calls, but not the data symbol _Py_NoneStruct."""
    names = re.findall(r"X\([^,]+,\s*(\w+),", (C_DIR / "python_bridge" / "python_api.h").read_text())
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    stub = tmp_path / "almost_python.c"
    stub.write_text("".join(f"void {name}(void) {{}}\n" for name in names if name != "Py_GetVersion")
                    + f'const char *Py_GetVersion(void) {{ return "{version}.0 (stub)"; }}\n')
    library = tmp_path / "libalmost_python.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(library), str(stub)], check=True)
    completed, _ = run_host(host, write_config(system, fmus, tmp_path, "file:///"), 1,
                            env={**MINIMAL_ENVIRONMENT, "PHANTOM_COSIM_LIBPYTHON": str(library)})
    assert completed.returncode == 4, completed.stderr[-3000:]
    assert "does not export Python's None object (_Py_NoneStruct): it is not a Python library" in completed.stderr


def test_a_python_pointed_at_by_the_variables_without_numpy_is_refused_before_it_starts(
        host, system, fmus, tmp_path):
    """The variables are the user's explicit choice: a Python home there whose site folders hold
    no numpy is named with the folders looked in, and no other Python is tried."""
    config = write_config(system, fmus, tmp_path, "file:///")
    # A Python home of this version without site-packages: the standard library, linked.
    real_stdlib = Path(sys.base_prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
    home = tmp_path / "bare-home"
    stdlib = home / "lib" / real_stdlib.name
    stdlib.mkdir(parents=True)
    for entry in real_stdlib.iterdir():
        if entry.name != "site-packages":
            (stdlib / entry.name).symlink_to(entry)
    removed = tmp_path / "removed-venv" / "lib" / "site-packages"
    completed, _ = run_host(host, config, 1, env={**MINIMAL_ENVIRONMENT, "PHANTOM_COSIM_PYTHONHOME": str(home),
                                                  "PHANTOM_COSIM_PYTHONPATH": str(removed)})
    assert completed.returncode == 4, completed.stderr[-3000:]
    assert "the PHANTOM_COSIM_* variables" in completed.stderr
    assert "no site folder of it holds numpy (looked in: none exists)" in completed.stderr
    assert "PHANTOM_COSIM_PYTHONPATH" in completed.stderr, completed.stderr
    assert "standard places" not in completed.stderr


@pytest.mark.parametrize("location, message", [
    ("http://example.org/resources", "it is not a file URI"),
    ("file://otherhost/tmp", "it names a file on another host"),
    ("file:///nonexistent/resources", "that folder does not exist"),
    ("file:///tmp/%zz", "'%' that is not followed by two hexadecimal digits"),
    ("file:///tmp%00/evil", "it holds %00, which no file name can contain"),
])
def test_a_bad_resource_location_fails_with_a_message(host, system, fmus, tmp_path, location, message):
    config = write_config(system, fmus, tmp_path, "file:///")
    lines = config.read_text().splitlines()
    fields = lines[0].split("\t")
    fields[3] = location
    config.write_text("\n".join(["\t".join(fields)] + lines[1:]) + "\n")
    completed, _ = run_host(host, config, 1)
    assert completed.returncode == 4, completed.stderr[-3000:]
    assert message in completed.stderr


@pytest.mark.slow
@pytest.mark.skipif(VALGRIND is None, reason="valgrind is not installed")
@pytest.mark.parametrize("free", ["in-order", "never"])
def test_valgrind_sees_no_invalid_access_in_the_fmu_binaries(host, flavour_system, flavour_fmus, tmp_path, free):
    from test_exit import errors_in_fmu_binary

    log = tmp_path / "valgrind.log"
    config = write_config(flavour_system, flavour_fmus, tmp_path, "file:/")
    completed, rows = run_host(host, config, 20, free=free,
                               env={**MINIMAL_ENVIRONMENT, "PYTHONMALLOC": "malloc"},
                               prefix=[VALGRIND, "--error-limit=no", "--num-callers=40", f"--log-file={log}"])
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert len(rows) == 22
    text = log.read_text()
    assert "ERROR SUMMARY" in text
    assert errors_in_fmu_binary(text) == []


@pytest.fixture(scope="module")
def libcosim_host(tmp_path_factory):
    libcosimpy = pytest.importorskip("libcosimpy")
    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    library = Path(libcosimpy.__file__).parent / "libcosimc" / "libcosimc.so"
    binary = tmp_path_factory.mktemp("libcosim_host") / "libcosim_host"
    subprocess.run(["gcc", "-O1", "-Wall", "-o", str(binary), str(HOST_SOURCE.parent / "libcosim_host.c"), "-ldl"],
                   check=True)
    return [str(binary), str(library)]


@pytest.mark.parametrize("end", ["destroy", "keep"])
def test_libcosim_in_a_native_process_runs_the_ssp_unchanged(libcosim_host, flavour_system, flavour_ssp, default_run,
                                                            end):
    """libcosim (C++) reads the outputs in Initialization Mode and exchanges them Jacobi-style:
    one step of delay per connection, 0.15 mm at most on this task, from t = 0."""
    loaded, _ = flavour_system
    tip = [str(loaded.components["plant"].variables[f"p[{i}]"].value_reference) for i in (1, 2, 3)]
    steps = 2500
    completed = subprocess.run([*libcosim_host, str(flavour_ssp), str(round(STEP * 1e9)), str(steps), "plant", *tip,
                                end], capture_output=True, text=True, timeout=600, env=MINIMAL_ENVIRONMENT)
    assert completed.returncode == 0, completed.stderr[-3000:]
    rows = np.loadtxt(completed.stdout.splitlines())
    assert rows.shape == (steps, 4)
    gap = np.linalg.norm(rows[:, 1:] - default_run.vector("plant.p")[1:steps + 1], axis=1)
    assert gap.max() < 0.15e-3
