"""The FMU binary's C sources build clean: no warning under -Wall -Wextra and gcc's static
analyzer (leaks, NULL dereferences, double frees on every path, unchecked allocations), and the
library links no Python symbol (it loads in any process and finds Python at run time)."""

import shutil
import subprocess

import pytest

from phantom_cosim.compiler import WARNINGS
from phantom_cosim.fmu.binary import BINARY_LIBRARIES, SOURCE_DIR, binary_flags

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")


def test_the_binary_builds_without_a_warning_under_the_static_analyzer(tmp_path):
    sources = sorted(SOURCE_DIR.glob("*.c"))
    assert len(sources) > 1  # split by concern
    completed = subprocess.run(
        ["gcc", "-shared", "-fPIC", "-O2", *WARNINGS, "-Werror", "-fanalyzer", "-fvisibility=hidden",
         *binary_flags("package.module", "Block", "guid"), "-o", str(tmp_path / "Block.so"), *map(str, sources),
         *BINARY_LIBRARIES], capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr[-5000:]
    assert completed.stderr == ""


def test_the_built_binary_needs_only_the_c_library(fmus, tmp_path):
    import zipfile

    with zipfile.ZipFile(fmus["plant"]) as archive:
        binary = tmp_path / "PhantomPlant.so"
        binary.write_bytes(archive.read("binaries/linux64/PhantomPlant.so"))
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(binary)], capture_output=True, text=True,
                               check=True).stdout.split()
    assert not [symbol for symbol in undefined if symbol.startswith(("Py", "_Py"))]
    exported = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True,
                              check=True).stdout.split()[2::3]
    assert set(exported) - {name for name in exported if name.startswith("fmi2")} == {
        "phantom_cosim_python_process_v1"}
