import shutil
import subprocess
from pathlib import Path

import pytest

from phantom_cosim.fmu.build import build_fmus
from phantom_cosim.fmu.platforms import ALL, selected_platforms

NATIVE_HOST_SOURCE = Path(__file__).parent / "native_host" / "host.c"


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """The three FMUs, freshly built from this checkout into a temporary build folder, with
    binaries for every platform this machine can build (the tests of the win64 and darwin64
    binaries read them; the Python-free twins carry the same)."""
    return build_fmus(tmp_path_factory.mktemp("build"), platforms=selected_platforms([ALL]))


@pytest.fixture(scope="session")
def ssp(fmus, tmp_path_factory):
    """The .ssp packed from ssp/ and the freshly built FMUs."""
    from phantom_cosim.fmu.build import build_ssp

    return build_ssp(next(iter(fmus.values())).parent.parent, fmus)


@pytest.fixture(scope="session")
def native_fmus(fmus):
    """The Python-free twins of the three FMUs, built beside them."""
    from phantom_cosim.fmu.build import build_native_fmus

    return build_native_fmus(next(iter(fmus.values())).parent.parent, fmus)


@pytest.fixture(scope="session")
def fmi3_fmus(fmus):
    """The Python-free FMUs as FMI 3.0 FMUs."""
    from phantom_cosim.fmu.build import build_native_fmus

    return build_native_fmus(next(iter(fmus.values())).parent.parent, fmus, "3.0")


@pytest.fixture(scope="session")
def native_ssp(native_fmus):
    """The .ssp of the Python-free FMUs."""
    from phantom_cosim.fmu.build import NATIVE_SSP_NAME, build_ssp

    return build_ssp(next(iter(native_fmus.values())).parent.parent, native_fmus, NATIVE_SSP_NAME)


@pytest.fixture(scope="session")
def fmi3_ssp(fmi3_fmus):
    """The .ssp of the FMI 3.0 FMUs (the same SSD)."""
    from phantom_cosim.fmu.build import FMI3_SSP_NAME, build_ssp

    return build_ssp(next(iter(fmi3_fmus.values())).parent.parent, fmi3_fmus, FMI3_SSP_NAME)


@pytest.fixture(scope="session", params=["python", "native"])
def flavour(request):
    """Each flavour of the FMUs in turn: the tests that take it hold for both."""
    return request.param


@pytest.fixture(scope="session")
def flavour_fmus(flavour, request):
    """The three FMUs of the flavour."""
    return request.getfixturevalue("fmus" if flavour == "python" else "native_fmus")


@pytest.fixture(scope="session")
def flavour_ssp(flavour, request):
    """The .ssp of the flavour."""
    return request.getfixturevalue("ssp" if flavour == "python" else "native_ssp")


@pytest.fixture(scope="session")
def flavour_system(flavour_ssp):
    """The flavour's .ssp, loaded, with its parameter values."""
    from phantom_cosim.master.parameters import resolve_parameters
    from phantom_cosim.master.ssp import load_system

    with load_system(flavour_ssp) as loaded:
        yield loaded, resolve_parameters(loaded)


@pytest.fixture(scope="session")
def default_run(ssp):
    """The default task with the report's gains, no gravity compensation (one run per session)."""
    from phantom_cosim.master.run import simulate

    return simulate(ssp)


@pytest.fixture(scope="session", autouse=True)
def unpack_cache(tmp_path_factory):
    """The suite's cache (unpacked archives, compiled binaries) is a folder of its own, not the
    user's; the xdist workers of one run share it, as processes may (binaries compiled once)."""
    import os

    base = tmp_path_factory.getbasetemp()
    folder = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "shared-cache"
    folder.mkdir(exist_ok=True)
    previous = os.environ.get("PHANTOM_COSIM_CACHE")
    os.environ["PHANTOM_COSIM_CACHE"] = str(folder)
    yield folder
    if previous is None:
        del os.environ["PHANTOM_COSIM_CACHE"]
    else:
        os.environ["PHANTOM_COSIM_CACHE"] = previous


@pytest.fixture(scope="session")
def host(tmp_path_factory):
    """The C host of native_host/host.c, built for this machine."""
    from phantom_cosim.fmu.binary import fmi2_headers

    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    binary = tmp_path_factory.mktemp("host") / "host"
    subprocess.run(["gcc", "-O1", "-Wall", f"-I{fmi2_headers()}", "-o", str(binary), str(NATIVE_HOST_SOURCE), "-ldl",
                    "-lpthread"], check=True)
    return binary


@pytest.fixture(scope="session")
def system(ssp):
    """The default .ssp, loaded, with its parameter values."""
    from phantom_cosim.master.parameters import resolve_parameters
    from phantom_cosim.master.ssp import load_system

    with load_system(ssp) as loaded:
        yield loaded, resolve_parameters(loaded)


@pytest.fixture(scope="session")
def foreign(tmp_path_factory):
    """The foreign fixture FMUs of tests/foreign/ by name (FMUs this project did not build), built once."""
    from foreign_fmus import NAMES, build

    folder = tmp_path_factory.mktemp("foreign")
    return {name: build(name, folder) for name in NAMES}


@pytest.fixture(scope="session")
def recorded_build(ssp, native_ssp, fmi3_ssp):
    """The session's build folder (every output build_all writes, in its layout, for every
    platform this machine builds), recorded as up to date, so that a command run on it (a
    benchmark, a documentation block) does not build again, nor into the checkout."""
    from phantom_cosim.fmu.build import record_build, up_to_date

    folder = ssp.parent
    assert native_ssp.parent == fmi3_ssp.parent == folder
    record_build(folder, selected_platforms([ALL]))
    assert up_to_date(folder)
    return folder
