"""The platforms the FMUs' binary is built for, and the compilers that build it.

zig's C compiler (the ``ziglang`` package on PyPI, no system install) builds all three from
this machine: linux64 against glibc 2.17 (the manylinux2014 floor, so the binary loads on
distributions back to 2014), win64 against the Universal C Runtime, and darwin64 for x86_64
and arm64 from macOS 11 on, joined into one universal library. Without it, linux64 is built
with the machine's own compiler (then it needs this machine's glibc or newer) and win64 with
MinGW-w64 if installed; darwin64 is then missing.

A build makes this machine's platform unless asked for more (``selected_platforms``): the first
time zig links for a target it builds that target's C runtime, which for win64 (MinGW-w64's)
takes minutes.
"""

from __future__ import annotations

import hashlib
import importlib.util
import platform
import shutil
import struct
import subprocess
import sys
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from ..compiler import native_compiler

GLIBC_FLOOR = "2.17"
MACOS_FLOOR = "11.0"  # the first macOS on arm64; zig's own default is its newest


@dataclass(frozen=True)
class Toolchain:
    """One compiler for one architecture of a platform."""

    compiler: tuple[str, ...]
    flags: tuple[str, ...]
    libraries: tuple[str, ...]
    described: str
    first_use: str = ""  # what the compiler does once on a machine before its first library, and how long


    @property
    def identity(self) -> str:
        """What the compiled objects depend on besides the sources: the command and its version."""
        return hashlib.sha256("\0".join([*self.compiler, *self.flags, compiler_version(self.compiler)])
                              .encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Platform:
    """An FMI 2.0 platform folder (binaries/<name>), its library suffix and its toolchains (two
    for darwin64, joined into a universal library)."""

    name: str
    suffix: str
    toolchains: tuple[Toolchain, ...]


@cache
def compiler_version(compiler: tuple[str, ...]) -> str:
    # In a folder of its own: zig cc for a macOS target leaves an empty a.o where it runs, even
    # for --version (it had landed in the checkout, and been committed).
    with tempfile.TemporaryDirectory(prefix="phantom_cosim_cc_") as folder:
        completed = subprocess.run([*compiler, "--version"], capture_output=True, text=True, cwd=folder)
    return completed.stdout.strip()


def _zig() -> tuple[str, ...] | None:
    if importlib.util.find_spec("ziglang") is None:
        return None
    return (sys.executable, "-m", "ziglang", "cc")


# zig cc keeps a frame pointer in every function: three instructions of each FMI call and of
# each function under it (gcc leaves it out at -O2 already).
SPEED_FLAGS = ("-fomit-frame-pointer",)
POSIX_FLAGS = ("-fPIC", "-fvisibility=hidden", *SPEED_FLAGS)
# Binaries without symbol table or debug information: those name the folders the build ran in
# (and a PE's carries its link time), so two builds of the same sources would differ.
REPRODUCIBLE_LINK_FLAGS = ("-s",)
LINUX_LIBRARIES = ("-Wl,--no-undefined", "-ldl", "-lpthread", "-lm")
WINDOWS_LIBRARIES = ("-lpsapi", "-ladvapi32")
# What zig builds the first time it links for each target (into its own cache), and how long
# that took with an empty cache on a 2-core machine (2026-12-22, `phantom-cosim build
# --platforms all`; win64's took 4 min while other jobs shared the cores).
ZIG_FIRST_USE = {
    "linux64": f"on a fresh machine zig first builds glibc {GLIBC_FLOOR}'s stub libraries and its compiler "
               "runtime: about 20 s",
    "win64": "on a fresh machine zig first builds the MinGW-w64 C runtime: about 2 min on 2 cores",
    "darwin64": "on a fresh machine zig first builds its compiler runtime: about 10 s for each architecture",
}
HOW_TO_GET = {
    "linux64": "pip install ziglang (or a gcc on x86_64 Linux)",
    "win64": "pip install ziglang (or the Debian package gcc-mingw-w64-x86-64)",
    "darwin64": "pip install ziglang",
}


def available_platforms() -> tuple[list[Platform], dict[str, str]]:
    """The platforms this machine can build binaries for, and for each other one how to get it."""
    zig = _zig()
    platforms: list[Platform] = []
    if zig:
        platforms.append(Platform("linux64", ".so", (Toolchain(
            (*zig, "-target", f"x86_64-linux-gnu.{GLIBC_FLOOR}"), POSIX_FLAGS, LINUX_LIBRARIES,
            f"zig cc for x86_64 Linux, glibc {GLIBC_FLOOR}", ZIG_FIRST_USE["linux64"]),)))
    elif sys.platform.startswith("linux") and platform.machine() == "x86_64" and shutil.which("gcc"):
        compiler = tuple(native_compiler("the linux64 binary"))
        platforms.append(Platform("linux64", ".so", (Toolchain(
            compiler, POSIX_FLAGS, LINUX_LIBRARIES, f"{compiler[0]} (needs this machine's glibc or newer)"),)))
    mingw = shutil.which("x86_64-w64-mingw32-gcc")
    if zig or mingw:
        compiler = (*zig, "-target", "x86_64-windows-gnu") if zig else (mingw,)
        platforms.append(Platform("win64", ".dll", (Toolchain(
            compiler, SPEED_FLAGS, WINDOWS_LIBRARIES, "zig cc for x86_64 Windows" if zig else "MinGW-w64 gcc",
            ZIG_FIRST_USE["win64"] if zig else ""),)))
    if zig:
        platforms.append(Platform("darwin64", ".dylib", tuple(Toolchain(
            (*zig, "-target", f"{arch}-macos.{MACOS_FLOOR}"), POSIX_FLAGS, ("-Wl,-undefined,error",),
            f"zig cc for {arch} macOS {MACOS_FLOOR}", ZIG_FIRST_USE["darwin64"])
            for arch in ("x86_64", "aarch64"))))
    built = {p.name for p in platforms}
    return platforms, {name: how for name, how in HOW_TO_GET.items() if name not in built}


ALL = "all"  # --platforms all: every platform this machine can build


class PlatformError(ValueError):
    """A platform asked for that is unknown, or that this machine cannot build."""


def selected_platforms(names: Iterable[str] | None = None) -> list[Platform]:
    """The platforms ``names`` asks for (``all``: every one this machine can build), in the order
    linux64, win64, darwin64; by default this machine's own, the one its hosts load (every
    buildable one when FMI 2.0 names none for it). PlatformError names a platform unknown or not
    buildable here, and what builds it."""
    import fmpy

    platforms, missing = available_platforms()
    if names is None:
        return [p for p in platforms if p.name == fmpy.platform] or platforms
    asked = set(names)
    unknown = sorted(asked - {*HOW_TO_GET, ALL})
    if unknown:
        raise PlatformError(f"no platform {', '.join(unknown)}: give {', '.join(HOW_TO_GET)} or {ALL}, "
                            "comma-separated")
    if ALL in asked:
        return platforms
    lacking = [name for name in HOW_TO_GET if name in asked and name in missing]
    if lacking:
        raise PlatformError("this machine cannot build " + "; ".join(f"{name} ({missing[name]})" for name in lacking))
    return [p for p in platforms if p.name in asked]


def platforms_in(names: Iterable[str]) -> list[str]:
    """The platforms an FMU carries, from its archive's entry ``names``: its binaries/ folders
    (FMI 2.0 platform names, or FMI 3.0 platform tuples)."""
    return sorted({name.split("/")[1] for name in names if name.startswith("binaries/") and name.count("/") == 2})


def library_name_flags(target_platform: Platform, model: str) -> list[str]:
    """Linker flags that name the library for what it is: a Mach-O library records its own
    path (its install name), which would otherwise be the folder it was built in."""
    return [f"-Wl,-install_name,@rpath/{model}.dylib"] if target_platform.name == "darwin64" else []


# Mach-O: a thin 64-bit library starts with MH_MAGIC_64 (little-endian), a universal one with
# FAT_MAGIC (big-endian), then for each architecture its CPU type, subtype, offset, size and
# alignment (mach-o/fat.h).
MACHO_MAGIC_64 = 0xFEEDFACF
FAT_MAGIC = 0xCAFEBABE
FAT_ALIGNMENT = 14  # 2**14 bytes, the page size of arm64 macOS


def _aligned(offset: int) -> int:
    return -(-offset // (1 << FAT_ALIGNMENT)) << FAT_ALIGNMENT


def universal_library(thin: list[Path], target: Path) -> Path:
    """Join thin 64-bit Mach-O libraries into one universal library, as lipo -create does."""
    parts = [path.read_bytes() for path in thin]
    headers, layout = [], []
    offset = _aligned(8 + 20 * len(parts))  # past the fat header and one entry per part
    for data in parts:
        magic, cpu_type, cpu_subtype = struct.unpack_from("<III", data)
        if magic != MACHO_MAGIC_64:
            raise ValueError(f"not a thin 64-bit Mach-O library (magic {magic:#x})")
        headers.append(struct.pack(">IIIII", cpu_type, cpu_subtype, offset, len(data), FAT_ALIGNMENT))
        layout.append(offset)
        offset = _aligned(offset + len(data))
    with open(target, "wb") as out:
        out.write(struct.pack(">II", FAT_MAGIC, len(parts)) + b"".join(headers))
        for start, data in zip(layout, parts):
            out.seek(start)
            out.write(data)
    return target
