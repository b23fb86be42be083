"""The FMUs allocate through the host's FMI 2.0 memory callbacks (section 2.1.5: instances, FMU
states, message buffers) and have freed through freeMemory all they allocated by the time the
instance is freed, states the host left unfreed included (``native_host/counted_memory.c``)."""

import shutil
import subprocess

import pytest
from fmpy import read_model_description

from helpers import MINIMAL_ENVIRONMENT
from phantom_cosim.cache import unpacked
from phantom_cosim.fmu.binary import fmi2_headers
from test_native_host import HOST_SOURCE

DRIVER_SOURCE = HOST_SOURCE.parent / "counted_memory.c"


@pytest.fixture(scope="module")
def counted_memory(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    binary = tmp_path_factory.mktemp("counted_memory") / "counted_memory"
    subprocess.run(["gcc", "-O1", "-Wall", f"-I{fmi2_headers()}", "-o", str(binary), str(DRIVER_SOURCE), "-ldl"],
                   check=True)
    return binary


@pytest.mark.parametrize("component", ["plant", "controller"])
def test_every_allocation_goes_through_the_host_and_is_freed_with_the_instance(counted_memory, flavour_fmus,
                                                                             component):
    fmu = flavour_fmus[component]
    description = read_model_description(str(fmu))
    folder = unpacked(fmu)
    binary = folder / "binaries" / "linux64" / f"{description.coSimulation.modelIdentifier}.so"
    completed = subprocess.run([str(counted_memory), str(binary), description.guid, (folder / "resources").as_uri()],
                               capture_output=True, text=True, timeout=300, env=MINIMAL_ENVIRONMENT)
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert completed.stdout.splitlines() == ["refused read 3", "allocated before the free some", "outstanding 0",
                                             "foreign frees 0"]
