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
    assert ("phantom-cosim: the FMUs carry no binary for win64 (pip install ziglang (or the Debian package "
            "gcc-mingw-w64-x86-64)); darwin64 (pip install ziglang)\n") in stderr
    # progress the whole way: what is built, for which platforms, each FMU as it is done, and the total
    assert f"phantom-cosim: building into {tmp_path}: 3 FMUs in 3 flavours with binaries for linux64, and" in stderr
    done = re.findall(r"^phantom-cosim:   (\w+/\w+\.fmu) \(.*\): \d+\.\d s$", stderr, re.MULTILINE)
    assert sorted(done) == sorted(f"{folder}/{model}.fmu" for folder in ("fmus", "native", "fmi3")
                                  for model in ("LinePlanner", "CartesianPid", "PhantomPlant"))
    assert re.search(r"^phantom-cosim: built in \d+ s: PhantomCosim.ssp, PhantomCosimNative.ssp, "
                     r"PhantomCosimFmi3.ssp$", stderr, re.MULTILINE)
    assert "phantom-cosim: PhantomCosim.ssp: its FMUs (fmus/) carry binaries for linux64\n" in stderr
    assert "yet" not in stderr  # nothing this machine could add
    with zipfile.ZipFile(tmp_path / "fmus" / "PhantomPlant.fmu") as archive:
        assert sorted(name for name in archive.namelist() if name.startswith("binaries/")) == [
            "binaries/linux64/PhantomPlant.so"]
    # a platform this machine cannot build is refused before anything is built, with what builds it
    with pytest.raises(SystemExit) as refused:
        main(["build", "--build-dir", str(tmp_path / "mac"), "--platforms", "linux64,darwin64"])
    assert refused.value.code == 2
    assert "this machine cannot build darwin64 (pip install ziglang)" in capsys.readouterr().err
    assert not (tmp_path / "mac").exists()


def _binaries_and_documented_platforms(fmu):
    """The binaries/ folders of an FMU, and the platforms its documentation page names."""
    import zipfile

    with zipfile.ZipFile(fmu) as archive:
        page = archive.read("documentation/index.html").decode()
        folders = sorted({name.split("/")[1] for name in archive.namelist() if name.startswith("binaries/")})
    return folders, re.search(r"Binaries: ([\w, -]+)\.", page).group(1)


def test_a_build_carries_this_machines_platform_and_the_others_on_request_which_a_rebuild_keeps(
        tmp_path, monkeypatch, capsys):
    """`build` makes linux64 only unless asked (zig's C runtime for win64 takes minutes the first
    time), says what each .ssp's FMUs carry and how to add the rest; asking for more builds
    again, and the FMUs of all three flavours carry what was asked; a later build keeps it."""
    from phantom_cosim.app.cli import main
    from phantom_cosim.fmu.build import up_to_date
    from phantom_cosim.fmu.platforms import available_platforms

    if {"linux64", "win64"} - {p.name for p in available_platforms()[0]}:
        pytest.skip("needs zig (pip install ziglang) for linux64 and win64")
    monkeypatch.setenv("PHANTOM_COSIM_CACHE", str(tmp_path / "cache"))  # the binary's sources compiled afresh
    build_dir = tmp_path / "build"
    assert main(["build", "--build-dir", str(build_dir)]) == 0
    lines = capsys.readouterr().err.splitlines()
    # the stage before the first FMU is done: compiling, with what, and what takes long the first time
    stage = next(i for i, line in enumerate(lines) if line.startswith(
        "phantom-cosim:   linux64: compiling the C sources of the pythonfmu FMUs' binary with zig cc for x86_64 "
        "Linux, glibc 2.17, once per compiler and sources (on a fresh machine zig first builds"))
    assert stage < next(i for i, line in enumerate(lines) if "fmus/LinePlanner.fmu (pythonfmu)" in line)
    assert lines[-4:-1] == ["phantom-cosim: PhantomCosim.ssp: its FMUs (fmus/) carry binaries for linux64",
                            "phantom-cosim: PhantomCosimNative.ssp: its FMUs (native/) carry binaries for linux64",
                            "phantom-cosim: PhantomCosimFmi3.ssp: its FMUs (fmi3/) carry binaries for x86_64-linux"]
    assert lines[-1].startswith(f"phantom-cosim: the FMUs carry no binary for win64, darwin64 yet: 'phantom-cosim "
                                f"build --platforms all --build-dir {build_dir}' adds them (win64: on a fresh machine")
    for folder, carried in [("fmus", ["linux64"]), ("native", ["linux64"]), ("fmi3", ["x86_64-linux"])]:
        for fmu in (build_dir / folder).glob("*.fmu"):
            assert _binaries_and_documented_platforms(fmu) == (carried, "linux64"), fmu
    assert up_to_date(build_dir)
    assert not up_to_date(build_dir, ["linux64", "win64"])

    assert main(["build", "--build-dir", str(build_dir), "--platforms", "win64,linux64"]) == 0
    err = capsys.readouterr().err
    assert "3 FMUs in 3 flavours with binaries for linux64, win64, and" in err
    assert "phantom-cosim: PhantomCosimFmi3.ssp: its FMUs (fmi3/) carry binaries for x86_64-linux, x86_64-windows\n" \
        in err
    for folder, carried in [("fmus", ["linux64", "win64"]), ("native", ["linux64", "win64"]),
                            ("fmi3", ["x86_64-linux", "x86_64-windows"])]:
        for fmu in (build_dir / folder).glob("*.fmu"):
            assert _binaries_and_documented_platforms(fmu) == (carried, "linux64, win64"), fmu
    # the default keeps what the folder carries (a `run` that rebuilds drops no platform)
    assert up_to_date(build_dir)
    assert main(["build", "--build-dir", str(build_dir)]) == 0
    assert f"phantom-cosim: {build_dir} is up to date" in capsys.readouterr().err
    assert not up_to_date(build_dir, ["linux64"])  # asked for exactly linux64: built again without win64

    with pytest.raises(SystemExit) as refused:
        main(["build", "--build-dir", str(build_dir), "--platforms", "linux32"])
    assert refused.value.code == 2
    assert "no platform linux32: give linux64, win64, darwin64 or all, comma-separated" in capsys.readouterr().err


def test_a_build_folder_that_is_a_file_is_refused_with_a_message(tmp_path):
    import subprocess

    from helpers import COMMAND

    (tmp_path / "build").write_text("a file")
    completed = subprocess.run(COMMAND + ["build", "--build-dir", str(tmp_path / "build")], capture_output=True,
                               text=True, timeout=600)
    assert completed.returncode == 1
    assert f"phantom-cosim: error: the build folder {tmp_path / 'build'} is a file" in completed.stderr
    assert "Traceback" not in completed.stderr
