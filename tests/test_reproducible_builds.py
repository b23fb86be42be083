"""Same sources, same bytes: two builds of one checkout give identical .fmu and .ssp files, a
build whose inputs have not changed is skipped, and the sources/ of the Python-free FMUs
compile to the shipped bits without the build's flags."""

import platform
import re
import shutil
import subprocess
import time
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import fmpy
import pytest
from fmpy.model_description import read_build_description

from phantom_cosim.app.cli import main
from phantom_cosim.fmu.build import SSP_NAMES, build_all, up_to_date
from phantom_cosim.fmu.native import equations
from phantom_cosim.fmu.platforms import ALL
from phantom_cosim.fmu.reproducible import DATED_SOURCES

CHECKOUT = Path(__file__).resolve().parent.parent
OUTPUTS = ["PhantomCosim.ssp", "PhantomCosimNative.ssp", "PhantomCosimFmi3.ssp",
           *(f"{folder}/{model}.fmu" for folder in ("fmus", "native", "fmi3")
             for model in ("PhantomPlant", "CartesianPid", "LinePlanner"))]


def _mtimes(folder: Path) -> dict[str, int]:
    return {path.relative_to(folder).as_posix(): path.stat().st_mtime_ns for path in folder.rglob("*")}


@pytest.mark.slow
def test_two_builds_of_one_checkout_are_the_same_bytes_and_an_unchanged_one_is_skipped(tmp_path, monkeypatch,
                                                                                          capsys):
    first, second = tmp_path / "first", tmp_path / "second"
    build_all(first, platforms=[ALL])
    # The second with a cache of its own: every binary compiled again, none reused from the first.
    monkeypatch.setenv("PHANTOM_COSIM_CACHE", str(tmp_path / "cache"))
    build_all(second, platforms=[ALL])
    for name in OUTPUTS:
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    # Without SOURCE_DATE_EPOCH, the date of the last commit of the FMUs' sources (none outside a checkout).
    committed = subprocess.run(["git", "-C", str(CHECKOUT), "log", "-1", "--format=%ct", "--", *DATED_SOURCES],
                               capture_output=True, text=True).stdout.strip()
    for folder in ("fmus", "native", "fmi3"):
        with zipfile.ZipFile(first / folder / "PhantomPlant.fmu") as archive:
            assert archive.namelist() == sorted(archive.namelist())
            date = fmpy.read_model_description(first / folder / "PhantomPlant.fmu").generationDateAndTime
            if committed:
                when = time.gmtime(int(committed))
                # a zip entry holds the time in 2-second steps (MS-DOS time): odd seconds round down
                assert {item.date_time for item in archive.infolist()} == {(*when[:5], when[5] // 2 * 2)}
                assert date == time.strftime("%Y-%m-%dT%H:%M:%SZ", when), folder
            else:
                assert {item.date_time for item in archive.infolist()} == {(1980, 1, 1, 0, 0, 0)}
                assert date is None, folder

    before = _mtimes(second)
    capsys.readouterr()
    assert main(["build", "--build-dir", str(second)]) == 0
    printed = capsys.readouterr()
    assert f"phantom-cosim: {second} is up to date" in printed.err
    # every .ssp the build wrote, one path a line (the FMI 3.0 one was left out)
    assert printed.out.splitlines() == [str(second / name) for name in
                                        ("PhantomCosim.ssp", "PhantomCosimNative.ssp", "PhantomCosimFmi3.ssp")]
    assert all((second / name).is_file() for name in SSP_NAMES)
    assert _mtimes(second) == before

    assert main(["build", "--build-dir", str(second), "--force"]) == 0
    assert "up to date" not in capsys.readouterr().err
    assert _mtimes(second) != before
    assert all((first / name).read_bytes() == (second / name).read_bytes() for name in OUTPUTS)

    # Built again when an output was changed, or an input: the date a build records.
    assert up_to_date(second)
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    assert not up_to_date(second)
    monkeypatch.delenv("SOURCE_DATE_EPOCH")
    with open(second / "native" / "LinePlanner.fmu", "ab") as damaged:
        damaged.write(b"\0")
    assert not up_to_date(second)


def test_source_date_epoch_gives_the_generation_date_and_the_zip_times(fmus, tmp_path, monkeypatch):
    from phantom_cosim.fmu.build import build_block_fmu
    from phantom_cosim.fmu.native.build import build_native_fmu

    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")  # 2023-11-14 22:13:20 UTC
    planner = build_block_fmu([Path(__file__).parent.parent / "fmus" / "planner" / "line_planner.py"], "LinePlanner",
                              tmp_path / "LinePlanner.fmu")
    fmi3 = build_native_fmu(planner, "planner", Path(__file__).parent.parent / "fmus" / "planner" / "line_planner.py",
                            "LinePlanner", tmp_path / "fmi3" / "LinePlanner.fmu", "3.0")
    for fmu in (planner, fmi3):
        with zipfile.ZipFile(fmu) as archive:
            assert 'generationDateAndTime="2023-11-14T22:13:20Z"' in archive.read("modelDescription.xml").decode()
            assert {item.date_time for item in archive.infolist()} == {(2023, 11, 14, 22, 13, 20)}


@pytest.mark.parametrize("value", ["yesterday", "-5", " 12", "\u00b2", "4354819200", "99999999999999999999"])
def test_a_malformed_source_date_epoch_is_bad_input_named_in_one_line(value, tmp_path, monkeypatch, capsys):
    """Not a date a zip entry can hold (1980 to 2107; earlier ones are stamped 1980): '\u00b2' is a digit to
    str.isdigit but not to int(), 4354819200 is 2108-01-01, the last one past any time_t."""
    monkeypatch.setenv("SOURCE_DATE_EPOCH", value)
    assert main(["build", "--build-dir", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error == (f"phantom-cosim: error: SOURCE_DATE_EPOCH={value!r} is not a number of seconds since "
                     "1970-01-01 UTC from 0 to 4354819199 (2107-12-31, the latest a zip entry holds): a non-negative "
                     "integer, e.g. the last commit's: git log -1 --format=%ct\n")
    assert not any(tmp_path.iterdir())  # refused before anything was built


def test_the_fmi3_build_description_carries_the_flags_the_bits_depend_on(fmi3_fmus, tmp_path):
    """A tool that rebuilds from sources/buildDescription.xml (valid by the FMI 3.0 schema) is told
    -ffp-contract=off."""
    for fmu in fmi3_fmus.values():
        read_build_description(str(fmu), validate=True)  # raises when the schema refuses it
        with zipfile.ZipFile(fmu) as archive:  # fmpy does not read compilerOptions
            root = ElementTree.fromstring(archive.read("sources/buildDescription.xml"))
        assert [files.get("compilerOptions") for files in root.iter("SourceFileSet")] == ["-ffp-contract=off"]


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")
def test_gcc_fuses_no_multiply_add_in_the_generated_equations_without_the_flag(tmp_path):
    """gcc ignores the standard FP_CONTRACT pragma and fuses by default where the target has an
    FMA (-mfma here, aarch64 always): the generated C says fp-contract=off to gcc too."""
    def fused_instructions(source: str) -> int:
        for name, text in {**equations.generate(), equations.SOURCE_NAME: source}.items():
            (tmp_path / name).write_text(text)
        assembly = subprocess.run(["gcc", "-O2", "-mfma", "-S", "-o", "-", str(tmp_path / equations.SOURCE_NAME)],
                                  capture_output=True, text=True, check=True).stdout
        return len(re.findall(r"\bvf(n?)m(add|sub)", assembly))

    generated = equations.generate()[equations.SOURCE_NAME]
    assert fused_instructions(re.sub(r"#if defined\(__clang__\).*?#endif\n", "", generated, flags=re.S)) > 0
    assert fused_instructions(generated) == 0


@pytest.mark.skipif(shutil.which("gcc") is None or platform.machine() != "x86_64", reason="needs gcc for x86-64")
def test_no_source_of_a_python_free_fmu_compiles_to_a_fused_multiply_add(native_fmus, fmi3_fmus, tmp_path):
    """A host that rebuilds sources/ for a CPU with an FMA and lets the compiler fuse everywhere
    (-ffp-contract=fast) gets the shipped bits: the generated equations say fp-contract=off, and
    the hand-written C has no multiply feeding an add. (Flags that reorder arithmetic, such as
    -ffast-math, change results whatever the code says.)"""
    fused = {}
    for fmu in [*native_fmus.values(), *fmi3_fmus.values()]:
        folder = tmp_path / f"{fmu.parent.name}-{fmu.stem}"
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder)
        for source in sorted((folder / "sources").glob("*.c")):
            assembly = subprocess.run(["gcc", "-O2", "-march=haswell", "-ffp-contract=fast", f"-I{source.parent}",
                                       "-S", "-o", "-", str(source)], capture_output=True, text=True, check=True).stdout
            count = len(re.findall(r"\bvfn?m(add|sub)", assembly))
            if count:
                fused[f"{folder.name}/{source.name}"] = count
    assert fused == {}
