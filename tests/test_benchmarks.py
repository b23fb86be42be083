"""Every benchmark runs in its quick mode and prints its tables, so that none can rot. The shape
of the output is checked, never a time."""

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"

# script -> lines (or their beginnings) its quick run prints
EXPECTED = {
    "accuracy.py": ["IK(FK(q)) - q over 200 random reachable q", "plant FMU vs scipy DOP853",
                    "co-simulation vs in-process loop", "libcosim vs this master", "segment switches at"],
    "bench_cosim.py": ["| runner | wall (s) | real-time factor |", "| project master |", "| libcosimpy |",
                       "step median, project master / in-process loop:",
                       "| where | simulate() (s) | fmpy simulate_ssp (s) | fmpy / simulate() |",
                       "| call | pythonfmu binary | project binary | pythonfmu / project |",
                       "| fmi2DoStep (the planner's model work included) |", "| part | us per step | share |",
                       "| stop (s) | h (ms) | steps | wall (s) | us per step |", "plant FMU vs scipy DOP853"],
    "bench_fmi3.py": ["FMI calls per macro step", "| FMI 2.0 |", "| FMI 3.0 |",
                      "ratio FMI 3.0 / FMI 2.0, native plan:", "ratio FMI 3.0 / FMI 2.0, Python path:"],
    "bench_memory.py": [" stop (s)     steps  peak RSS (MB)   ratio  wall (s)  results.csv (MB)",
                        "     0.05        50", "      0.1       100"],
    "bench_native.py": ["| FMUs | process with 0 steps (s) | with 300 steps (s) | 0-step spread (s) | per step (us) |",
                        "per-step ratio pythonfmu / native:", "| FMUs | wall (s) | per step (us) |",
                        "phantom-cosim tune, 2 evaluations, 1 worker"],
    "bench_realtime.py": ["unpaced:", " factor  target (s)  wall (s)  wall/target", "      1       0.050",
                          "      2       0.025"],
    "bench_sweep.py": ["2 runs of 0.05 s", "| executor | sweep wall (s) | runs per second |", "| 2 workers |",
                       "| instances kept and reset (fmi2Reset) |", "| instantiated and freed per run |"],
    "bench_waits.py": ["what a user waits for (wall s, median of 1,",
                       "| command | pythonfmu | Python-free FMI 2.0 | Python-free FMI 3.0 |",
                       "| run, default task (3 s) | ", "| sweep, 16 runs of the default task | ",
                       "| tune, 150 evaluations | "],
    "bench_tune.py": ["(1) best cost after n evaluations", "| nelder-mead | ", "(2) evaluations per second",
                      "| native | cmaes |", "(3) Dask:", "(4) PROJECTION, not a measurement"],
}
NEEDS = {"accuracy.py": "libcosimpy", "bench_cosim.py": "libcosimpy"}  # a module it imports


def quick_run(script: str, build_dir: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(BENCHMARKS / script), "--quick", "--build-dir", str(build_dir),
                           *extra], capture_output=True, text=True, timeout=600)


def test_every_benchmark_is_covered():
    assert sorted(EXPECTED) == sorted(p.name for p in BENCHMARKS.glob("*.py")
                                      # fmi_floor: bench_cosim's; bench_instructions: test_bench_instructions.py;
                                      # record.py runs the others with --record
                                      if p.name not in ("options.py", "fmi_floor.py", "bench_instructions.py",
                                                        "record.py"))


@pytest.mark.parametrize("script", sorted(EXPECTED))
def test_quick_mode_prints_its_tables(script, recorded_build):
    if script in NEEDS:
        pytest.importorskip(NEEDS[script])
    if script == "bench_native.py" and shutil.which("gcc") is None:
        pytest.skip("no C compiler for the C host")
    from phantom_cosim.fmu.build import BUILD_STAMP

    recorded = (recorded_build / BUILD_STAMP).stat().st_mtime_ns
    completed = quick_run(script, recorded_build)
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert (recorded_build / BUILD_STAMP).stat().st_mtime_ns == recorded, "the benchmark built again"
    lines = completed.stdout.splitlines()
    for expected in EXPECTED[script]:
        assert any(line.startswith(expected) or expected in line for line in lines), (expected, completed.stdout)
    if script == "bench_native.py":
        # the C host's per-step cost is a positive number or said to be below the noise, never negative
        rows = [line for line in lines if line.startswith(("| pythonfmu | ", "| native | ")) and line.count("|") == 6]
        assert len(rows) == 2, completed.stdout
        for row in rows:
            cell = row.split("|")[-2].strip()
            assert cell == "below the noise" or (re.fullmatch(r"\d+\.\d\d", cell) and float(cell) > 0), row


def test_native_refuses_too_few_repeats(recorded_build):
    completed = quick_run("bench_native.py", recorded_build, "--repeats", "1")
    assert completed.returncode == 2
    assert "Traceback" not in completed.stderr
    assert "--repeats 1: at least 3" in completed.stderr.splitlines()[-1]


def bench_native_module():
    sys.path.insert(0, str(BENCHMARKS))
    spec = importlib.util.spec_from_file_location("bench_native", BENCHMARKS / "bench_native.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_native_per_step_cost_within_the_noise_is_no_number():
    per_step_cost = bench_native_module().per_step_cost
    # 0-step runs spread over 0.25 s; the loops take 0.05-0.2 s longer: within the noise
    assert per_step_cost([0.50, 0.75, 0.60], [0.55, 0.95, 0.70], 1000) == (None, pytest.approx(0.25))
    # a start-up that happened to take longer than the loop: still no (negative) number
    assert per_step_cost([0.90, 0.50, 0.60], [0.70, 0.60, 0.65], 1000)[0] is None
    # quiet start-ups (spread 0.002 s), loops 0.3 s longer: 0.3 s / 3000 steps
    assert per_step_cost([0.500, 0.502, 0.501], [0.800, 0.803, 0.801], 3000) == (pytest.approx(1e-4),
                                                                                   pytest.approx(0.002))


def test_record_writes_what_a_successful_benchmark_printed_with_its_command_date_and_commit(tmp_path):
    script = tmp_path / "bench_example.py"
    script.write_text(f"import os, sys\nsys.path.insert(0, {str(BENCHMARKS)!r})\n"
                      "from options import benchmark_parser, run_benchmark\n"
                      "def main():\n    args = benchmark_parser('An example.').parse_args()\n"
                      "    print('| a | b |\\nratios:\\n| x | y |\\n|---|---|\\n| 1 | 2 |')\n"
                      "    return int(os.environ.get('FAIL', '0'))\n"
                      "raise SystemExit(run_benchmark(main))\n")
    target = tmp_path / "figures.md"
    completed = subprocess.run([sys.executable, str(script), "--record", str(target), "--build-dir", "b"],
                               capture_output=True, text=True, timeout=60)
    assert completed.returncode == 0, completed.stderr
    header, *body = target.read_text().splitlines()
    assert re.fullmatch(r"Recorded 20\d\d-\d\d-\d\d \d\d:\d\d UTC by `python benchmarks/bench_example.py "
                        r"--build-dir b` at commit [0-9a-f]{7,}( with uncommitted changes)?, .*:", header), header
    # a Markdown table (its |---| rule) as a table of the page; the other lines as printed
    assert body == ["", "```text", "| a | b |", "ratios:", "```", "", "| x | y |", "|---|---|", "| 1 | 2 |"]
    target.unlink()
    failed = subprocess.run([sys.executable, str(script), "--record", str(target)], capture_output=True, text=True,
                            timeout=60, env={**os.environ, "FAIL": "1"})
    assert failed.returncode == 1 and failed.stdout.startswith("| a | b |\n")  # printed, but not recorded
    assert not target.exists()
