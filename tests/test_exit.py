"""A Python host that ran an FMU exits without touching freed memory of the FMU's binary.

pythonfmu 0.7.0's binary released its interpreter guard twice at process exit; whether the
heap corruption then aborted the process depended on the heap layout, so a plain run cannot
show such a fault reliably. valgrind sees an invalid access every time. (The native host's
exit is checked in test_native_host.py.)
"""

import os
import re
import shutil
import subprocess
import sys

import pytest

VALGRIND = shutil.which("valgrind")

SIMULATE = ("import sys; from fmpy import simulate_fmu; "
            "simulate_fmu(sys.argv[1], stop_time=0.01, output_interval=0.01)")


def errors_in_fmu_binary(valgrind_log: str) -> list[str]:
    """The valgrind error reports whose stack or block history runs through an FMU binary."""
    reports = re.split(r"\n==\d+== \n", valgrind_log)
    return [r for r in reports if "binaries/linux64/" in r and re.search(r"== (Invalid|Mismatched)", r)]


@pytest.mark.slow
@pytest.mark.skipif(VALGRIND is None, reason="valgrind is not installed")
def test_exit_touches_no_freed_memory_of_the_fmu_binary(fmus, tmp_path):
    log = tmp_path / "valgrind.log"
    completed = subprocess.run(
        [VALGRIND, "--error-limit=no", "--num-callers=40", f"--log-file={log}",
         sys.executable, "-c", SIMULATE, str(fmus["plant"])],
        env={**os.environ, "PYTHONMALLOC": "malloc", "TMPDIR": str(tmp_path)},
        capture_output=True, text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr[-2000:]
    text = log.read_text()
    assert "ERROR SUMMARY" in text  # valgrind ran the process to its end
    assert errors_in_fmu_binary(text) == []


TERMINATED_AT_SHUTDOWN = """
import sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy import extract


class Holder:
    # Terminates and frees its FMU when the interpreter tears its modules down, after Python
    # stopped running, as PyFMI's and fmpy's objects do at exit.
    def __init__(self, path):
        description = read_model_description(path)
        self.fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(path),
                             modelIdentifier=description.coSimulation.modelIdentifier, instanceName="late")
        self.fmu.instantiate(loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.fmu.doStep(0.0, 1e-3)

    def __del__(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        sys.stderr.write("terminated and freed\\n")


holder = Holder(sys.argv[1])
"""


def test_terminate_after_the_hosts_python_shut_down_is_quiet(fmus, tmp_path):
    completed = subprocess.run([sys.executable, "-c", TERMINATED_AT_SHUTDOWN, str(fmus["plant"])],
                               env={**os.environ, "TMPDIR": str(tmp_path)}, capture_output=True, text=True,
                               timeout=120)
    assert completed.returncode == 0, completed.stderr[-2000:]
    assert "Exception ignored" not in completed.stderr and "Error" not in completed.stderr, completed.stderr
    assert "terminated and freed" in completed.stderr
