"""A freed FMU state used again, or an instance freed twice, which FMI forbids, is refused or
ignored without reading freed memory: a C host does both under valgrind
(``native_host/free_twice.c``)."""

import shutil
import subprocess

import pytest
from fmpy import read_model_description

from helpers import MINIMAL_ENVIRONMENT
from phantom_cosim.cache import unpacked
from phantom_cosim.fmu.binary import fmi2_headers
from test_exit import errors_in_fmu_binary
from test_native_host import HOST_SOURCE, VALGRIND

DRIVER_SOURCE = HOST_SOURCE.parent / "free_twice.c"


@pytest.fixture(scope="module")
def free_twice(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    binary = tmp_path_factory.mktemp("free_twice") / "free_twice"
    subprocess.run(["gcc", "-O1", "-Wall", f"-I{fmi2_headers()}", "-o", str(binary), str(DRIVER_SOURCE), "-ldl"],
                   check=True)
    return binary


@pytest.mark.slow
@pytest.mark.skipif(VALGRIND is None, reason="valgrind is not installed")
def test_a_freed_state_or_instance_used_again_reads_no_freed_memory(free_twice, flavour_fmus, tmp_path):
    fmu = flavour_fmus["controller"]
    description = read_model_description(str(fmu))
    folder = unpacked(fmu)
    identifier = description.coSimulation.modelIdentifier
    binary = folder / "binaries" / "linux64" / f"{identifier}.so"
    log = tmp_path / "valgrind.log"
    completed = subprocess.run(
        [VALGRIND, "--error-limit=no", "--num-callers=40", f"--log-file={log}", str(free_twice), str(binary),
         description.guid, (folder / "resources").as_uri()],
        capture_output=True, text=True, timeout=600, env={**MINIMAL_ENVIRONMENT, "PYTHONMALLOC": "malloc"})
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert completed.stdout.splitlines() == ["get 0", "free state 0", "set freed state 3", "size of freed state 3",
                                             "serialize freed state 3", "free state again 3", "freed twice"]
    for function in ("fmi2SetFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2FreeFMUstate"):
        assert f"{function}: the state cannot be used: it is not a live state of this FMU" in completed.stderr
    text = log.read_text()
    assert "ERROR SUMMARY" in text
    assert errors_in_fmu_binary(text) == []
