"""The three FMUs under FMI4j (info.laht.fmi4j:fmi-import 0.38.0), a Java FMI library.

FMI4j hands the FMU a ``file:/`` resource URI (Java's ``File.toURI()``); the host adds up
time as t += h and runs with no Python environment set. It must track the project's master
to 1e-9 m over the whole run.
"""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from helpers import MINIMAL_ENVIRONMENT

HOST_DIR = Path(__file__).parent / "java_host"


@pytest.fixture(scope="module")
def java_host(tmp_path_factory):
    for tool in ("java", "javac", "mvn"):
        if shutil.which(tool) is None:
            pytest.skip(f"{tool} is not installed")
    work = tmp_path_factory.mktemp("java_host")
    fetched = subprocess.run(["mvn", "-q", "-B", "-f", str(HOST_DIR / "pom.xml"), "dependency:copy-dependencies",
                              f"-DoutputDirectory={work / 'lib'}"], capture_output=True, text=True, timeout=600)
    if fetched.returncode != 0:
        pytest.skip(f"Maven could not fetch FMI4j: {(fetched.stdout + fetched.stderr)[-500:]}")
    classpath = ":".join(str(jar) for jar in sorted((work / "lib").glob("*.jar")))
    subprocess.run(["javac", "-cp", classpath, "-d", str(work / "classes"), str(HOST_DIR / "GaussSeidel.java")],
                   check=True)
    return ["java", "-cp", f"{work / 'classes'}:{classpath}", "GaussSeidel"]


@pytest.mark.slow
def test_fmi4j_runs_the_three_fmus_as_the_project_master_does(java_host, flavour_fmus, default_run):
    steps = len(default_run.time) - 1
    fmus = [str(flavour_fmus[component]) for component in ("planner", "controller", "plant")]
    completed = subprocess.run([*java_host, str(steps), "0.001", *fmus], capture_output=True, text=True, timeout=600,
                               env=MINIMAL_ENVIRONMENT)
    assert completed.returncode == 0, completed.stderr[-3000:]
    rows = np.loadtxt(completed.stdout.splitlines())
    assert rows.shape == (steps + 1, 4)
    assert abs(rows[2000, 0] - 2.0) > 1e-14  # its time is added up, off the k h grid
    gap = np.linalg.norm(rows[:, 1:] - default_run.vector("plant.p"), axis=1)
    assert gap.max() <= 1e-9
