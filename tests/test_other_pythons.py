"""The FMUs built by the Python running the tests run in every CPython 3.10 to 3.13: in fmpy of
each (a virtual environment with numpy and fmpy only), and in the C host with each version's
libpython as its only Python. And a native host whose FMU names a Python that is gone (built
in a virtual environment since removed, or sent to a colleague) finds one itself.

Every run must give the project master's results within 1e-9 m (the same arithmetic in
another numpy may differ in the last bits)."""

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from helpers import MINIMAL_ENVIRONMENT
from test_native_host import RECORDED, run_host, table, write_config

PYENV = Path.home() / ".pyenv" / "versions"
FMPY_HOST = Path(__file__).parent / "native_host" / "fmpy_host.py"
STEPS = 300
TOLERANCE = 1e-9  # m and rad


def pyenv_python(minor: str) -> Path | None:
    """The newest pyenv Python of that minor version with a shared libpython, or None."""
    homes = sorted(PYENV.glob(f"{minor}.*"), key=lambda home: [int(part) for part in home.name.split(".")])
    homes = [home for home in homes if (home / "lib" / f"libpython{minor}.so.1.0").is_file()]
    return homes[-1] if homes else None


@pytest.fixture(scope="module", params=["3.10", "3.12", "3.13"])
def other_python(request, tmp_path_factory):
    minor = request.param
    home = pyenv_python(minor)
    if home is None:
        pytest.skip(f"no Python {minor} with a shared libpython under {PYENV}")
    venv = tmp_path_factory.mktemp(f"venv{minor}")
    subprocess.run([str(home / "bin" / "python3"), "-m", "venv", str(venv)], check=True)
    installed = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "numpy", "fmpy"],
                               capture_output=True, text=True, timeout=900)
    assert installed.returncode == 0, installed.stderr[-2000:]
    return SimpleNamespace(minor=minor, home=home, library=home / "lib" / f"libpython{minor}.so.1.0",
                           python=venv / "bin" / "python", site=venv / "lib" / f"python{minor}" / "site-packages")


def master_table(default_run):
    return np.column_stack([default_run[f"{name}.{variable}"] for name, variable in RECORDED])[:STEPS + 1]


@pytest.mark.slow
def test_the_c_host_runs_the_fmus_in_each_pythons_libpython(host, system, fmus, default_run, other_python,
                                                            tmp_path):
    config = write_config(system, fmus, tmp_path, "file:///")
    completed, rows = run_host(host, config, STEPS, env={
        **MINIMAL_ENVIRONMENT, "PHANTOM_COSIM_LIBPYTHON": str(other_python.library),
        "PHANTOM_COSIM_PYTHONHOME": str(other_python.home), "PHANTOM_COSIM_PYTHONPATH": str(other_python.site)})
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert np.abs(table(rows) - master_table(default_run)).max() <= TOLERANCE


@pytest.mark.slow
def test_fmpy_of_each_python_runs_the_fmus(system, fmus, default_run, other_python, tmp_path):
    config = write_config(system, fmus, tmp_path, "file:///")
    output = tmp_path / "rows.txt"
    completed = subprocess.run([str(other_python.python), str(FMPY_HOST), str(config), str(STEPS), repr(1e-3),
                                str(output)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr[-3000:]
    rows = {label: np.array([float(n) for n in numbers])
            for label, *numbers in (line.split() for line in output.read_text().splitlines())}
    assert np.abs(table(rows) - master_table(default_run)).max() <= TOLERANCE


def point_python_txt_at(folder: Path, library: Path, home: Path, site: Path) -> None:
    for python_txt in folder.glob("*/resources/python.txt"):
        python_txt.write_text(f"library = {library}\nhome = {home}\npath = {site}\n")


def test_an_fmu_whose_recorded_python_is_gone_finds_the_python_on_path(host, system, fmus, default_run, tmp_path):
    """Sent to a colleague: the Python named at build time does not exist on this machine, but a
    Python with numpy is on PATH (a virtual environment's brings its own site-packages)."""
    config = write_config(system, fmus, tmp_path, "file:///")
    gone = tmp_path / "colleague-never-had-this"
    point_python_txt_at(tmp_path, gone / "lib" / "libpython3.11.so.1.0", gone, gone / "site-packages")
    path = f"{Path(sys.executable).parent}:{MINIMAL_ENVIRONMENT['PATH']}"
    completed, rows = run_host(host, config, STEPS, env={**MINIMAL_ENVIRONMENT, "PATH": path})
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert np.abs(table(rows) - master_table(default_run)).max() <= TOLERANCE


def test_an_fmu_built_in_a_removed_virtual_environment_runs_in_its_base_python(host, system, fmus, default_run,
                                                                               tmp_path):
    """The venv's site folder is gone, its base Python (with numpy in its own site-packages)
    is not: the recorded library and home still serve."""
    if not (Path(sys.base_prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
            / "site-packages" / "numpy").is_dir():
        pytest.skip("the base Python of this environment has no numpy of its own")
    config = write_config(system, fmus, tmp_path, "file:///")
    for python_txt in tmp_path.glob("*/resources/python.txt"):
        kept = [line for line in python_txt.read_text().splitlines() if not line.startswith("path")]
        python_txt.write_text("\n".join([*kept, f"path = {tmp_path / 'removed-venv' / 'site-packages'}"]) + "\n")
    completed, rows = run_host(host, config, STEPS)
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert np.abs(table(rows) - master_table(default_run)).max() <= TOLERANCE


def test_with_no_usable_python_anywhere_the_message_lists_what_was_looked_at(host, system, fmus, tmp_path):
    config = write_config(system, fmus, tmp_path, "file:///")
    gone = tmp_path / "gone"
    point_python_txt_at(tmp_path, gone / "libpython3.11.so.1.0", gone, gone / "site-packages")
    empty = tmp_path / "empty-bin"
    empty.mkdir()
    # /usr and /usr/local are always looked at: a system Python there must lack numpy for this test.
    systems = [Path(f"/usr{local}/lib/x86_64-linux-gnu/libpython3.{m}.so.1.0") for m in range(10, 14)
               for local in ("", "/local")]
    systems = [library for library in systems if library.is_file()]
    if subprocess.run(["/usr/bin/python3", "-c", "import numpy"], capture_output=True).returncode == 0:
        pytest.skip("the system Python has numpy: this machine always has a usable Python")
    completed, _ = run_host(host, config, 1, env={**MINIMAL_ENVIRONMENT, "PATH": str(empty)})
    assert completed.returncode == 4, completed.stderr[-3000:]  # no crash
    assert "none usable was found" in completed.stderr
    assert f"the Python library '{gone / 'libpython3.11.so.1.0'}' does not exist" in completed.stderr
    if systems:
        assert "under /usr: no site folder of it holds numpy" in completed.stderr, completed.stderr
    else:
        assert "no other Python 3.10 to 3.13 with a shared library was found" in completed.stderr


def test_a_python_whose_folder_name_holds_a_space_and_a_non_ascii_letter_starts(host, system, fmus, default_run,
                                                                                tmp_path):
    """Its home, library and site folder reached through 'Python 3 ü' (a link to this Python)."""
    minor = f"{sys.version_info.major}.{sys.version_info.minor}"
    base = Path(sys.base_prefix)
    if not (base / "lib" / f"libpython{minor}.so.1.0").is_file():
        pytest.skip("this Python has no shared libpython")
    home = tmp_path / "Python 3 ü"
    home.symlink_to(base, target_is_directory=True)
    import numpy

    site = Path(numpy.__file__).resolve().parent.parent
    if site.is_relative_to(base.resolve()):
        site = home / site.relative_to(base.resolve())
    config = write_config(system, fmus, tmp_path, "file:///")
    completed, rows = run_host(host, config, STEPS, env={
        **MINIMAL_ENVIRONMENT, "PHANTOM_COSIM_LIBPYTHON": str(home / "lib" / f"libpython{minor}.so.1.0"),
        "PHANTOM_COSIM_PYTHONHOME": str(home), "PHANTOM_COSIM_PYTHONPATH": str(site)})
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert np.abs(table(rows) - master_table(default_run)).max() <= TOLERANCE
