"""A plain (not editable) install builds its FMUs and runs, from any folder."""

import os
import shutil
import site
import subprocess
import sys
from pathlib import Path

import pytest

REPOSITORY = Path(__file__).resolve().parents[1]


def zig_cache() -> Path:
    """zig's own cache of the C libraries it builds once per target (minutes for Windows'):
    shared with the new HOME, which is about the project's cache, not zig's."""
    configured = os.environ.get("ZIG_GLOBAL_CACHE_DIR")
    return Path(configured) if configured else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "zig"


@pytest.mark.slow
def test_a_non_editable_install_builds_and_runs_the_default_task(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    # The venv sees the packages of the environment running the tests (numpy, fmpy, ...), be it
    # the base interpreter or a virtual environment of its own, so only the project is installed.
    # (--system-site-packages would give the base interpreter's, which a venv's tests lack.)
    venv_site = next((venv / "lib").glob("python*/site-packages"))
    (venv_site / "tests_environment.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    # From a copy: setuptools builds in the source's build/ folder, which must stay the checkout's.
    source = tmp_path / "source"
    shutil.copytree(REPOSITORY, source, ignore=shutil.ignore_patterns(
        ".git", "build", "results", "__pycache__", "*.egg-info", ".hypothesis", ".ruff_cache"))
    installed = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--no-deps", str(source)],
                               capture_output=True, text=True, timeout=600)
    if installed.returncode != 0:
        pytest.fail(f"pip install . failed: {installed.stderr[-2000:]}")
    where = subprocess.run([str(venv / "bin" / "python"), "-c", "import phantom_cosim; print(phantom_cosim.__file__)"],
                           capture_output=True, text=True, cwd=tmp_path, check=True).stdout
    assert where.startswith(str(venv))  # the installed copy, not the checkout
    work = tmp_path / "work"
    work.mkdir()
    completed = subprocess.run([str(venv / "bin" / "phantom-cosim"), "run", "--stop-time", "0.2", "--out", "out"],
                               cwd=work, capture_output=True, text=True, timeout=600,
                               env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path / "home"),
                                    "ZIG_GLOBAL_CACHE_DIR": str(zig_cache())})
    assert completed.returncode == 0, completed.stderr
    assert (work / "out" / "results.csv").is_file() and (work / "out" / "tracking_error.png").is_file()
    assert (tmp_path / "home" / ".cache" / "phantom-cosim" / "build" / "PhantomCosim.ssp").is_file()
