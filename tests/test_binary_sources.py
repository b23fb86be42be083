"""The FMU binary's C sources build clean (no warning under -Wall -Wextra and gcc's static
analyzer: leaks, NULL dereferences, double frees on every path, unchecked allocations), and
each platform's library, read with lief (an ELF, PE and Mach-O reader), is what a host on that
platform can load: the FMI 2.0 functions exported, nothing of Python linked (Python is found
at run time), nothing asked of the system that an old one lacks."""

import re
import shutil
import subprocess
import zipfile

import pytest

from phantom_cosim.compiler import WARNINGS
from phantom_cosim.fmu.binary import binary_source_files, identity_flags, include_flags
from phantom_cosim.fmu.platforms import GLIBC_FLOOR, LINUX_LIBRARIES, MACOS_FLOOR, available_platforms

lief = pytest.importorskip("lief")
PROCESS_RECORD = "phantom_cosim_python_process_v2"
MACHO_LINKER_SYMBOLS = {"__mh_dylib_header", "___dso_handle"}  # the linker defines them in every dylib
# Every function of FMI 2.0's co-simulation interface (fmi2Functions.h).
FMI2_COSIMULATION = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
    "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
    "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus"}
# And of its Model Exchange interface: the shell is one for both (the Python slave's refuses to be
# instantiated for Model Exchange, and each of these functions refuses a co-simulation instance).
FMI2_MODEL_EXCHANGE = {
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
    "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
    "fmi2GetDerivatives", "fmi2GetNominalsOfContinuousStates"}
FMI2_EXPORTS = FMI2_COSIMULATION | FMI2_MODEL_EXCHANGE


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc")
def test_the_binary_builds_without_a_warning_under_the_static_analyzer(tmp_path):
    sources = [path for path in binary_source_files() if path.suffix == ".c"]
    assert len(sources) > 1  # split by concern
    completed = subprocess.run(
        ["gcc", "-shared", "-fPIC", "-O2", *WARNINGS, "-Werror", "-fanalyzer", "-fvisibility=hidden",
         *include_flags(), *identity_flags("package.module", "Block", "guid"), "-o", str(tmp_path / "Block.so"),
         *map(str, sources), *LINUX_LIBRARIES], capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr[-5000:]
    assert completed.stderr == ""


def test_no_source_includes_pythons_headers():
    """The binary runs in any CPython 3.10 to 3.13: it must not take one version's layouts."""
    for source in binary_source_files():
        assert not re.search(r'#include\s*[<"]Python\.h', source.read_text()), source.name


def binary_of(fmus, tmp_path, platform, suffix):
    with zipfile.ZipFile(fmus["plant"]) as archive:
        name = f"binaries/{platform}/PhantomPlant{suffix}"
        if name not in archive.namelist():
            pytest.skip(f"no {platform} binary was built: {available_platforms()[1].get(platform)}")
        path = tmp_path / f"PhantomPlant{suffix}"
        path.write_bytes(archive.read(name))
    return path


def test_the_linux_binary_exports_fmi_links_no_python_and_asks_for_no_newer_glibc_than_the_floor(fmus, tmp_path):
    binary = lief.parse(str(binary_of(fmus, tmp_path, "linux64", ".so")))
    assert binary.header.machine_type == lief.ELF.ARCH.X86_64
    exported = {symbol.name for symbol in binary.exported_symbols}
    assert exported == FMI2_EXPORTS | {PROCESS_RECORD}
    imported = {symbol.name for symbol in binary.imported_symbols}
    assert not [name for name in imported if name.startswith(("Py", "_Py"))]
    assert set(binary.libraries) <= {"libc.so.6", "libdl.so.2", "libpthread.so.0", "libm.so.6"}
    versions = {requirement.name for needed in binary.symbols_version_requirement
                for requirement in needed.get_auxiliary_symbols()}
    glibc = sorted(tuple(map(int, name.split("_")[1].split("."))) for name in versions if name.startswith("GLIBC_"))
    floor = tuple(map(int, GLIBC_FLOOR.split(".")))
    if "zig" not in " ".join(next(p for p in available_platforms()[0] if p.name == "linux64").toolchains[0].compiler):
        pytest.skip("built with the machine's gcc: the glibc floor holds only for zig's build")
    assert glibc and glibc[-1] <= floor, versions


def test_the_windows_binary_is_a_64_bit_dll_exporting_fmi_and_importing_only_windows_itself(fmus, tmp_path):
    binary = lief.parse(str(binary_of(fmus, tmp_path, "win64", ".dll")))
    assert binary.header.machine == lief.PE.Header.MACHINE_TYPES.AMD64
    assert binary.header.has_characteristic(lief.PE.Header.CHARACTERISTICS.DLL)
    assert {function.name for function in binary.exported_functions} == FMI2_EXPORTS | {PROCESS_RECORD}
    imported = {library.name.lower() for library in binary.imports}
    assert not [name for name in imported if "python" in name]
    assert all(name in {"kernel32.dll", "advapi32.dll"} or name.startswith("api-ms-win-crt-") for name in imported), \
        imported


def test_the_macos_binary_is_universal_exporting_fmi_and_needing_only_the_system(fmus, tmp_path):
    fat = lief.MachO.parse(str(binary_of(fmus, tmp_path, "darwin64", ".dylib")))
    architectures = {binary.header.cpu_type for binary in fat}
    assert architectures == {lief.MachO.Header.CPU_TYPE.X86_64, lief.MachO.Header.CPU_TYPE.ARM64}
    for binary in fat:
        assert binary.header.file_type == lief.MachO.Header.FILE_TYPE.DYLIB
        exported = {symbol.name for symbol in binary.exported_symbols} - MACHO_LINKER_SYMBOLS
        assert exported == {f"_{name}" for name in FMI2_EXPORTS | {PROCESS_RECORD}}
        # First its own install name (not the folder it was linked in), then what it needs.
        assert [library.name for library in binary.libraries] == ["@rpath/PhantomPlant.dylib",
                                                                  "/usr/lib/libSystem.B.dylib"]
        imported = {symbol.name for symbol in binary.imported_symbols}
        assert not [name for name in imported if name.startswith(("_Py", "__Py"))]
        oldest = [command.minos for command in binary.commands
                  if command.command == lief.MachO.LoadCommand.TYPE.BUILD_VERSION]
        assert oldest == [[int(part) for part in MACOS_FLOOR.split(".")] + [0]]  # loads from macOS 11 on


def test_asking_a_compiler_its_version_leaves_nothing_where_it_is_asked(tmp_path, monkeypatch):
    from phantom_cosim.fmu.platforms import compiler_version

    platforms, _ = available_platforms()
    monkeypatch.chdir(tmp_path)
    compiler_version.cache_clear()
    for platform in platforms:
        for toolchain in platform.toolchains:
            assert compiler_version(toolchain.compiler)
    assert list(tmp_path.iterdir()) == []
