"""Each FMU is self-contained (runs without the project installed) and passes fmpy validate."""

import json
import re
import shutil
import subprocess
import sys
import textwrap

import pytest
from fmpy.validation import validate_fmu

COMPONENTS = ["planner", "controller", "plant"]

# Run with -I; a finder refuses the project's package `phantom_cosim`, so an installed
# (editable or not) copy of the project cannot be used by accident: the FMU runs its own
# bundled package, `phantom_cosim_<digest>`.
ISOLATED_RUN = textwrap.dedent("""
    import json, sys, tempfile
    from pathlib import Path

    unzip_root = str(Path(tempfile.gettempdir()).resolve())

    class NoProject:
        def find_spec(self, fullname, path=None, target=None):
            if fullname == "phantom_cosim":
                raise ModuleNotFoundError("the project's package is not importable here")
            return None

    sys.meta_path.insert(0, NoProject())
    from fmpy import simulate_fmu
    result = simulate_fmu(sys.argv[1], stop_time=0.1, output_interval=0.01)
    bundled = [m.__file__ for name, m in sys.modules.items() if name.startswith("phantom_cosim_") and "." not in name]
    print(json.dumps({"rows": len(result), "last": [float(v) for v in result[-1]],
                      "modules": bundled, "unzip_root": unzip_root}))
""")


@pytest.mark.parametrize("component", COMPONENTS)
def test_fmu_runs_where_the_project_is_not_importable(fmus, component, tmp_path):
    unzip_root = tmp_path / "tmp"
    unzip_root.mkdir()
    completed = subprocess.run(
        [sys.executable, "-I", "-c", ISOLATED_RUN, str(fmus[component])],
        cwd=tmp_path, env={"TMPDIR": str(unzip_root), "PATH": "/usr/bin:/bin"},
        capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    report = json.loads(completed.stdout.strip().splitlines()[-1])
    assert report["rows"] == 11
    assert len(report["modules"]) == 1 and report["modules"][0].startswith(str(unzip_root.resolve()))
    # The same values as the FMU gives where the project is importable (this process).
    from fmpy import simulate_fmu
    here = simulate_fmu(str(fmus[component]), stop_time=0.1, output_interval=0.01)
    assert report["last"] == [float(v) for v in here[-1]]


@pytest.mark.parametrize("component", COMPONENTS)
def test_fmpy_validate_finds_no_problem(fmus, component):
    assert validate_fmu(str(fmus[component])) == []


def test_instantiating_an_fmu_leaves_sys_path_as_it_was(fmus):
    """The bundled package is on sys.path only while the slave module is imported: left there,
    it would shadow the host's own phantom_cosim in processes the host spawns (Dask workers
    inherit sys.path) and those would miss the modules the FMUs do not bundle."""
    from phantom_cosim.master.single_fmu import SingleFmu

    before = list(sys.path)
    fmu = SingleFmu(fmus["plant"])
    fmu.step(0.0, 1e-3)
    assert sys.path == before
    fmu.close()


def test_without_zig_the_build_ships_linux64_and_says_what_is_missing(monkeypatch, tmp_path, capsys):
    """A machine without zig and MinGW-w64: linux64 from gcc, and `build` names the two missing
    platforms with what provides each."""
    import zipfile

    from phantom_cosim.app.cli import main
    from phantom_cosim.fmu import platforms

    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    monkeypatch.setattr(platforms, "_zig", lambda: None)
    real_which = shutil.which
    monkeypatch.setattr(platforms.shutil, "which",
                        lambda name: None if name == "x86_64-w64-mingw32-gcc" else real_which(name))
    assert main(["build", "--build-dir", str(tmp_path)]) == 0
    stderr = capsys.readouterr().err
    assert ("the FMUs carry no binary for win64 (pip install ziglang (or the Debian package gcc-mingw-w64-x86-64)); "
            "darwin64 (pip install ziglang)") in stderr
    # progress the whole way: what is built, for which platforms, each FMU as it is done, and the total
    assert f"phantom-cosim: building into {tmp_path}: 3 FMUs in 3 flavours with binaries for linux64, and" in stderr
    done = re.findall(r"^phantom-cosim:   (\w+/\w+\.fmu) \(.*\): \d+\.\d s$", stderr, re.MULTILINE)
    assert sorted(done) == sorted(f"{folder}/{model}.fmu" for folder in ("fmus", "native", "fmi3")
                                  for model in ("LinePlanner", "CartesianPid", "PhantomPlant"))
    assert re.search(r"^phantom-cosim: built in \d+ s: PhantomCosim.ssp, PhantomCosimNative.ssp, "
                     r"PhantomCosimFmi3.ssp$", stderr, re.MULTILINE)
    with zipfile.ZipFile(tmp_path / "fmus" / "PhantomPlant.fmu") as archive:
        assert sorted(name for name in archive.namelist() if name.startswith("binaries/")) == [
            "binaries/linux64/PhantomPlant.so"]


def test_a_build_folder_that_is_a_file_is_refused_with_a_message(tmp_path):
    import subprocess

    from helpers import COMMAND

    (tmp_path / "build").write_text("a file")
    completed = subprocess.run(COMMAND + ["build", "--build-dir", str(tmp_path / "build")], capture_output=True,
                               text=True, timeout=600)
    assert completed.returncode == 1
    assert f"phantom-cosim: error: the build folder {tmp_path / 'build'} is a file" in completed.stderr
    assert "Traceback" not in completed.stderr
