"""FMUs that crash or hang in doStep (tests/foreign/misbehaving2, a planner): `check` and `run --fmu` run
them in a child process and report the crash or the hang, naming the call, with their outputs written."""

import json
import signal
import subprocess

import pytest

from foreign_fmus import MISBEHAVIOURS, build
from helpers import COMMAND

# How each misbehaviour ends the process the FMU runs in, as the message says it.
ENDINGS = {"segfault": f"with SIGSEGV ({signal.strsignal(signal.SIGSEGV)})",
           "abort": f"with SIGABRT ({signal.strsignal(signal.SIGABRT)})",
           "exit": "(exit status 3: an exit of the FMU's own)",
           "stack": f"with SIGSEGV ({signal.strsignal(signal.SIGSEGV)})"}
LIFE_CYCLE = "fmi: instantiate, initialize, step, terminate, free"


@pytest.fixture(scope="module")
def misbehaving(tmp_path_factory):
    folder = tmp_path_factory.mktemp("misbehaving")
    return {name: build("misbehaving2", folder, {"MISBEHAVE": name.upper()}) for name in MISBEHAVIOURS}


def command(args, cwd):
    return subprocess.run([*COMMAND, *args], cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("how", sorted(ENDINGS))
def test_check_fails_an_fmu_that_ends_its_process_naming_the_call_and_writes_its_report(how, misbehaving, native_ssp,
                                                                                         tmp_path):
    checked = command(["check", str(misbehaving[how]), "--ssp", str(native_ssp), "--out", "out"], tmp_path)
    assert checked.returncode == 1, checked.stderr
    assert "Traceback" not in checked.stderr
    said = f"planner: fmi2DoStep at t = 0 s {'killed' if how != 'exit' else 'ended'} the process it ran in"
    report = json.loads((tmp_path / "out" / "check.json").read_text())
    verdicts = {c["name"]: (c["status"], c["detail"]) for c in report["checks"]}
    assert report["passed"] is False and len(verdicts) == 8
    assert verdicts[LIFE_CYCLE] == ("fail", f"{said} {ENDINGS[how]}")
    # The checks that make no doStep still get their verdicts, from a new process.
    assert verdicts["fmi: forbidden sets refused"][0] == "pass"
    assert verdicts["interface: fits the system as the planner"][0] == "pass"
    assert verdicts["closed loop: default task"] == ("fail", f"{said} {ENDINGS[how]}")
    assert f"FAIL   {LIFE_CYCLE}  {said}" in checked.stdout


def test_check_stops_an_fmu_whose_do_step_never_returns_after_the_call_timeout(misbehaving, native_ssp, tmp_path):
    checked = command(["check", str(misbehaving["hang"]), "--ssp", str(native_ssp), "--out", "out",
                       "--call-timeout", "1"], tmp_path)
    assert checked.returncode == 1, checked.stderr
    verdicts = {c["name"]: c for c in json.loads((tmp_path / "out" / "check.json").read_text())["checks"]}
    assert verdicts[LIFE_CYCLE]["status"] == "fail"
    assert verdicts[LIFE_CYCLE]["detail"] == ("planner: fmi2DoStep at t = 0 s did not return within 1 s: the process "
                                              "it ran in was stopped (--call-timeout sets the limit)")
    assert verdicts["fmi: forbidden sets refused"]["status"] == "pass"
    assert command(["check", str(misbehaving["hang"]), "--call-timeout", "0"], tmp_path).returncode == 2
