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


def results_times(folder):
    lines = (folder / "results.csv").read_text().splitlines()
    return [float(line.split(",")[0]) for line in lines[1:]]


@pytest.mark.parametrize("how", ["abort", "segfault"])
def test_run_with_an_fmu_that_ends_its_process_names_the_component_and_the_call_and_keeps_the_rows(
        how, misbehaving, native_ssp, tmp_path):
    ran = command(["run", "--ssp", str(native_ssp), "--fmu", f"planner={misbehaving[how]}", "--param",
                   "planner.fail_at=0.5", "--stop-time", "1", "--out", "out"], tmp_path)
    said = f"planner: fmi2DoStep at t = 0.5 s killed the process it ran in {ENDINGS[how]}"
    assert ran.returncode == 1 and "Traceback" not in ran.stderr, ran.stderr
    assert f"phantom-cosim: error: {said}" in ran.stderr
    # Every point up to the one the failed step started from: 0, 1 ms, .., 0.5 s.
    assert results_times(tmp_path / "out") == pytest.approx([k * 1e-3 for k in range(501)], abs=1e-12)
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["error"] == said
    assert (tmp_path / "out" / "tracking_error.png").is_file()


def test_run_stops_an_fmu_whose_call_never_returns(misbehaving, native_ssp, tmp_path):
    ran = command(["run", "--ssp", str(native_ssp), "--fmu", f"planner={misbehaving['hang']}", "--param",
                   "planner.fail_at=0.25", "--stop-time", "1", "--call-timeout", "1", "--out", "out"], tmp_path)
    assert ran.returncode == 1, ran.stderr
    assert ("phantom-cosim: error: planner: fmi2DoStep at t = 0.25 s did not return within 1 s: the process it ran "
            "in was stopped (--call-timeout sets the limit)") in ran.stderr
    assert results_times(tmp_path / "out")[-1] == pytest.approx(0.25, abs=1e-12)


def test_a_replacement_in_its_child_process_gives_the_rows_of_the_run_in_process(native_fmus, native_ssp, tmp_path):
    alone = command(["run", "--ssp", str(native_ssp), "--stop-time", "0.5", "--out", "alone"], tmp_path)
    replaced = command(["run", "--ssp", str(native_ssp), "--fmu", f"controller={native_fmus['controller']}",
                        "--stop-time", "0.5", "--out", "replaced"], tmp_path)
    assert alone.returncode == 0 and replaced.returncode == 0, replaced.stderr
    assert (tmp_path / "alone" / "results.csv").read_bytes() == (tmp_path / "replaced" / "results.csv").read_bytes()


def test_a_signal_stops_a_run_in_a_child_process_at_a_step_with_the_rows_kept(native_fmus, native_ssp, tmp_path):
    from helpers import wait_until

    running = subprocess.Popen([*COMMAND, "run", "--ssp", str(native_ssp), "--fmu",
                                f"controller={native_fmus['controller']}", "--real-time", "--out", "out"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_until(lambda: (tmp_path / "out" / "results.csv.partial").is_file(), 30)
    running.send_signal(signal.SIGTERM)
    _, stderr = running.communicate(timeout=60)
    assert running.returncode == 128 + signal.SIGTERM, stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["error"].startswith("interrupted by SIGTERM at t = ")
    assert len(results_times(tmp_path / "out")) == metrics["results_rows"]
