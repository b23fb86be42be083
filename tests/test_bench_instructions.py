"""benchmarks/bench_instructions.py in its quick mode: every table it prints is there, its counts
and ratios are positive numbers, and its per-function counts add up to callgrind's totals."""

import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
SCRIPT = BENCHMARKS / "bench_instructions.py"
NUMBER = r"\d[\d,]*(?:\.\d+)?"


def benchmark_module():
    sys.path.insert(0, str(BENCHMARKS))
    spec = importlib.util.spec_from_file_location("bench_instructions", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def number(text: str) -> float:
    assert re.fullmatch(NUMBER, text.strip()), text
    return float(text.replace(",", ""))


def row(lines: list[str], start: str, cells: int | None = None) -> list[str]:
    """The one table row starting so (of ``cells`` cells, if given)."""
    found = [line for line in lines if line.startswith(start) and (cells is None or line.count("|") == cells + 1)]
    assert len(found) == 1, (start, lines)
    return [cell.strip() for cell in found[0].strip("|").split("|")]


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("valgrind") is None or shutil.which("gcc") is None, reason="needs valgrind and gcc")
def test_quick_mode_prints_the_counts_the_function_tables_and_the_tuning_ratio(tmp_path):
    from phantom_cosim.fmu.build import build_all

    build_all(tmp_path / "build")
    completed = subprocess.run([sys.executable, str(SCRIPT), "--quick", "--build-dir", str(tmp_path / "build")],
                               capture_output=True, text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr[-3000:]
    lines = completed.stdout.splitlines()
    assert "the plain C program's q equals both flavours' to the bit" in lines
    plain = row(lines, "| plain C | run_steps |")
    assert number(plain[2]) > 0
    for flavour, prefix, get, set_, calls in (("FMI 2.0", "fmi2", "GetReal", "SetReal", 18),
                                              ("FMI 3.0", "fmi3", "GetFloat64", "SetFloat64", 6)):
        loop = row(lines, f"| {flavour} FMUs |")
        shipped, unstripped, ratio = number(loop[2]), number(loop[3]), number(loop[4])
        assert shipped > 0 and ratio > 0
        assert shipped == unstripped  # -s strips symbols, not instructions: the tables describe the shipped code
        functions = [row(lines, f"| {prefix}{name} |", 7) for name in (get, set_, "DoStep")]
        assert [int(f[1]) for f in functions] == [calls, calls, 3]
        # the loop calls nothing else: the three functions' counts add up to the loop's (each rounded)
        assert abs(sum(number(f[5]) for f in functions) - unstripped) <= 3
        assert any(line.startswith(f"{flavour}, the 10 most instructions per macro step") for line in lines)
    assert number(row(lines, "| phantom-cosim tune |", 2)[1]) > 0
    assert number(row(lines, "| plain C, the same model steps |")[1]) > 0
    search = number(row(lines, "| its search (the line `search: ... in ... s` it prints) |")[1])
    assert 0 < search <= number(row(lines, "| phantom-cosim tune |", 2)[1])
    ratio = [line for line in lines if line.startswith("tune / plain C: ")]
    assert len(ratio) == 1
    whole, part = re.fullmatch(r"tune / plain C: (\S+); its search / plain C: (\S+) \(the rest, .*\)",
                               ratio[0]).groups()
    assert number(whole) >= number(part) > 0
    phases = [number(row(lines, f"| {phase} |")[1]) for phase in ("set-up", "steps", "metrics")]
    assert all(ms > 0 for ms in phases)
    assert abs(number(row(lines, "| whole run |")[1]) - sum(phases)) <= 0.002  # each printed to 0.001 ms
    dask = [line for line in lines if line.startswith("Dask / serial: ")]
    if any(line.startswith("tuning on Dask: skipped: ") for line in lines):
        assert not dask
    else:
        serial, workers = map(number, row(lines, "| its search |", 3)[1:])
        assert serial > 0 and workers > 0 and len(dask) == 1
        one_map = [line for line in lines if " tuning runs in one map " in line]
        assert len(one_map) == 1 and all(number(cell) > 0 for cell in one_map[0].strip("|").split("|")[1:])


def test_a_generated_function_gone_from_the_sources_fails_loudly(tmp_path):
    """The plain program follows the FMUs' generated code: a function renamed there stops the
    benchmark with its name, rather than measuring something else."""
    module = benchmark_module()
    (tmp_path / "phantom_equations.h").write_text(
        "void phantom_fkine(void);\nvoid phantom_pid_outputs(void);\nvoid phantom_advance_integral(void);\n"
        "void phantom_rk4_step(void);\n")
    with pytest.raises(module.BenchmarkError, match="declares no phantom_rk4_substep"):
        module.build_plain_loop(tmp_path, tmp_path, toolchain=None)
