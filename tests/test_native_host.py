"""The plant FMU in a native (C) host that is not a Python process, as the README describes."""

import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from phantom_cosim.single_fmu import SingleFmu

HOST_SOURCE = Path(__file__).parent / "native_host" / "host.c"
LIBPYTHON = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    binary = tmp_path_factory.mktemp("host") / "host"
    subprocess.run(["gcc", "-O1", "-Wall", "-o", str(binary), str(HOST_SOURCE), "-ldl"], check=True)
    return binary


def run_host(host, fmu, tmp_path, env):
    unzipped = tmp_path / "fmu"
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(unzipped)
    description = read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in description.modelVariables}
    arguments = [str(host), str(unzipped / "binaries" / "linux64" / "PhantomPlant.so"),
                 (unzipped / "resources").as_uri(), description.guid, "100", "0.001",
                 str(refs["q[1]"]), str(refs["q[2]"]), str(refs["q[3]"]), str(refs["tau[1]"])]
    return subprocess.run(arguments, capture_output=True, text=True, timeout=120, env=env)


def test_native_host_needs_libpython_preloaded(host, fmus, tmp_path):
    completed = run_host(host, fmus["plant"], tmp_path, {"PATH": "/usr/bin:/bin"})
    assert completed.returncode == 3 and "undefined symbol: _Py_NoneStruct" in completed.stderr


def test_native_host_with_libpython_preloaded_computes_what_fmpy_computes(host, fmus, tmp_path):
    if not LIBPYTHON.is_file():
        pytest.skip(f"this Python has no shared libpython ({LIBPYTHON})")
    site_packages = str(Path(np.__file__).parent.parent)
    completed = run_host(host, fmus["plant"], tmp_path,
                         {"PATH": "/usr/bin:/bin", "LD_PRELOAD": str(LIBPYTHON), "PYTHONPATH": site_packages,
                          "PYTHONHOME": sys.base_prefix})
    assert completed.returncode == 0, completed.stderr
    native = np.array([float(v) for v in completed.stdout.split()])
    reference = SingleFmu(fmus["plant"], instance_name="plant")
    for k in range(100):
        reference.set("tau[1]", 0.01)
        reference.step(k * 0.001, 0.001)
    expected = reference.get_vector("q")
    reference.close()
    assert native.shape == (3,), completed.stderr
    assert np.array_equal(native, expected)
    assert sys.platform.startswith("linux")
