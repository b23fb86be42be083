"""Build the three FMUs in both flavours, and an .ssp of each, into a build folder.

Each pythonfmu FMU (``fmus/``) bundles the pure model code and the FMU base class under
``resources/``, so it runs in any Python that has numpy, without this project installed. Its
Python-free twin (``native/``, :mod:`phantom_cosim.fmu.native`) has the same interface and
needs nothing but the C library. Every FMU of a build carries binaries for the same platforms:
this machine's, and the others asked for (``build --platforms``), which a rebuild keeps.
"""

from __future__ import annotations

import hashlib
import json
import shlex
import sys
import tempfile
import time
import zipfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from ..cache import cache_root, file_digest
from ..compiler import CompilerError
from ..outputs import OutputError, write_atomically
from .binary import install_binary
from .bundle import RUNTIME_PARTS
from .docs import add_documentation
from .platforms import Platform, available_platforms, platforms_in, selected_platforms
from .reproducible import source_date_epoch, write_zip

PACKAGE_DIR = Path(__file__).resolve().parent.parent  # the project's package, phantom_cosim


def _sources_root() -> tuple[Path, bool]:
    """Where fmus/ and ssp/ are: the source checkout, or (after ``pip install .``) the copy
    installed under ``<prefix>/share/phantom-cosim``; and whether it is the checkout."""
    checkout = PACKAGE_DIR.parent.parent
    if (checkout / "fmus").is_dir() and (checkout / "ssp").is_dir():
        return checkout, True
    return Path(sys.prefix) / "share" / "phantom-cosim", False


SOURCES_ROOT, IN_CHECKOUT = _sources_root()
FMU_SOURCE_DIR = SOURCES_ROOT / "fmus"
SSP_SOURCE_DIR = SOURCES_ROOT / "ssp"
# A checkout builds into its own build/; an installed package into the user's cache.
DEFAULT_BUILD_DIR = SOURCES_ROOT / "build" if IN_CHECKOUT else cache_root() / "build"
SSP_NAME = "PhantomCosim.ssp"
NATIVE_SSP_NAME = "PhantomCosimNative.ssp"  # the same system of the Python-free FMUs
FMI3_SSP_NAME = "PhantomCosimFmi3.ssp"  # and of their FMI 3.0 twins
SSP_NAMES = (SSP_NAME, NATIVE_SSP_NAME, FMI3_SSP_NAME)  # every .ssp a build writes
FMU_FOLDERS = dict(zip(SSP_NAMES, ("fmus", "native", "fmi3")))  # the folder of each .ssp's FMUs
# What the last build was made of and wrote: an unchanged build is skipped.
BUILD_STAMP = ".build-inputs.json"
# How long a build for this machine's platform alone takes on 2 cores (linux64, 2026-12-22,
# `phantom-cosim build` with empty caches, then with zig's cache kept).
BUILD_TIME = ("for this machine's platform alone about 15 s on 2 cores, 40 s the first time on a machine; "
              "each stage is named below")

@dataclass(frozen=True)
class Block:
    component: str
    model: str
    script: Path

    @property
    def fmu_name(self) -> str:
        return f"{self.model}.fmu"


BLOCKS = (
    Block("planner", "LinePlanner", FMU_SOURCE_DIR / "planner" / "line_planner.py"),
    Block("controller", "CartesianPid", FMU_SOURCE_DIR / "controller" / "cartesian_pid.py"),
    Block("plant", "PhantomPlant", FMU_SOURCE_DIR / "plant" / "phantom_plant.py"),
)


class BuildError(RuntimeError):
    """The FMU sources are missing or an FMU could not be built."""


def build_block_fmu(scripts: list[Path], class_name: str, destination: Path, platforms: list[Platform] | None = None,
                    progress: Callable[[str], None] | None = None) -> Path:
    """One FMU of a BlockSlave class defined in ``scripts[0]`` (which may import the other
    scripts), with the project's binaries for ``platforms`` (by default this machine's);
    ``progress`` hears of a compiler's first use."""
    from pythonfmu import FmuBuilder

    path = Path(FmuBuilder.build_FMU(scripts[0], dest=destination, project_files=scripts[1:],
                                     needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True))
    install_binary(path, scripts, class_name, selected_platforms() if platforms is None else platforms, progress)
    return path


def _timed(progress: Callable[[str], None] | None, what: str, build: Callable[[], Path]) -> Path:
    """``build()``, then ``progress`` hears what was built and how long it took."""
    start = time.monotonic()
    path = build()
    if progress is not None:
        progress(f"  {what}: {time.monotonic() - start:.1f} s")
    return path


def build_fmus(build_dir: Path = DEFAULT_BUILD_DIR, progress: Callable[[str], None] | None = None,
               platforms: list[Platform] | None = None) -> dict[str, Path]:
    """Build every FMU into ``build_dir/fmus`` with binaries for ``platforms`` (by default this
    machine's); returns component name -> FMU path. ``progress`` hears of each FMU as it is done."""
    missing = [str(block.script) for block in BLOCKS if not block.script.is_file()]
    if missing:
        raise BuildError(f"FMU scripts not found: {', '.join(missing)} (they come with a source checkout "
                         "or with 'pip install' of the project, under <prefix>/share/phantom-cosim)")
    fmu_dir = Path(build_dir) / "fmus"
    fmu_dir.mkdir(parents=True, exist_ok=True)
    built = {}
    with tempfile.TemporaryDirectory(prefix="phantom_cosim_docs_") as work:
        for block in BLOCKS:
            def build(block=block) -> Path:
                path = build_block_fmu([block.script], block.model, fmu_dir / block.fmu_name, platforms, progress)
                add_documentation(path, block.model, block.script.parent / "cross-check", Path(work))
                return path
            built[block.component] = _timed(progress, f"fmus/{block.fmu_name} (pythonfmu)", build)
    return built


def build_native_fmus(build_dir: Path, fmus: dict[str, Path], fmi_version: str = "2.0",
                      progress: Callable[[str], None] | None = None) -> dict[str, Path]:
    """The Python-free twins of the built FMUs ``fmus`` into ``build_dir/native`` (FMI 2.0) or
    ``build_dir/fmi3`` (FMI 3.0), each with binaries for the platforms its twin carries;
    ``progress`` hears of each as it is done."""
    from .native.build import build_native_fmu

    name = "native" if fmi_version == "2.0" else "fmi3"
    folder = Path(build_dir) / name
    return {block.component: _timed(progress, f"{name}/{block.fmu_name} (Python-free, FMI {fmi_version})",
                                    lambda block=block: build_native_fmu(
                                        fmus[block.component], block.component, block.script, block.model,
                                        folder / block.fmu_name, fmi_version))
            for block in BLOCKS}


def build_ssp(build_dir: Path, fmus: dict[str, Path], name: str = SSP_NAME) -> Path:
    """Pack ``ssp/`` (SSD and .ssv files) and the built FMUs into ``build_dir/name``."""
    ssd = SSP_SOURCE_DIR / "SystemStructure.ssd"
    if not ssd.is_file():
        raise BuildError(f"system description not found: {ssd}")
    entries = {path.relative_to(SSP_SOURCE_DIR).as_posix(): path.read_bytes()
               for path in SSP_SOURCE_DIR.rglob("*") if path.is_file()}
    entries.update({f"resources/{fmu.name}": fmu.read_bytes() for fmu in fmus.values()})
    return write_zip(Path(build_dir) / name, entries)


def _input_files() -> dict[str, Path]:
    """Every file a build output depends on by a name that does not depend on where it is:
    bundled code, FMU scripts, references, SSP, builder, pythonfmu's modules, the FMI headers."""
    import pythonfmu

    from .binary import fmi2_headers

    roots = {PACKAGE_DIR.parent: [PACKAGE_DIR / part for part in (*RUNTIME_PARTS, "fmu", "__init__.py")],
             SOURCES_ROOT: [FMU_SOURCE_DIR, SSP_SOURCE_DIR], Path(pythonfmu.__file__).parent.parent:
             [Path(pythonfmu.__file__).parent], fmi2_headers().parent: [fmi2_headers()]}
    return {f"{index}/{path.relative_to(base).as_posix()}": path
            for index, (base, parts) in enumerate(roots.items()) for root in parts
            for path in ([root] if root.is_file() else sorted(root.rglob("*")))
            if path.is_file() and "__pycache__" not in path.parts}


def _inputs_digest(platforms: list[Platform]) -> str:
    """A digest of everything that goes into a build: the input files, the ``platforms`` built
    and their toolchains, the Python that resources/python.txt names, matplotlib (the reference
    plots) and SOURCE_DATE_EPOCH."""
    import matplotlib

    from .binary import python_location_text

    digest = hashlib.sha256()
    for name, path in _input_files().items():
        digest.update(f"{name}\0{file_digest(path)}\n".encode())
    for p in platforms:
        for toolchain in p.toolchains:
            digest.update(f"{p.name} {toolchain.identity} {' '.join(toolchain.libraries)}\n".encode())
    digest.update(f"{python_location_text()}\nmatplotlib {matplotlib.__version__}\n"
                  f"SOURCE_DATE_EPOCH={source_date_epoch()}\n".encode())
    return digest.hexdigest()


def _outputs(build_dir: Path) -> list[Path]:
    """Every file a build writes, the .ssp of the pythonfmu FMUs first."""
    return [build_dir / name for name in SSP_NAMES] + \
        [build_dir / folder / block.fmu_name for folder in FMU_FOLDERS.values() for block in BLOCKS]


def _record(build_dir: Path, platforms: list[Platform], inputs: str) -> dict:
    return {"platforms": [p.name for p in platforms], "inputs": inputs,
            "outputs": {path.relative_to(build_dir).as_posix(): file_digest(path)
                        for path in _outputs(build_dir) if path.is_file()}}


def _recorded(build_dir: Path) -> dict | None:
    """The stamp of the last build in ``build_dir``, None if there is none (or it is unreadable)."""
    try:
        recorded = json.loads((Path(build_dir) / BUILD_STAMP).read_text())
    except (OSError, ValueError):
        return None
    return recorded if isinstance(recorded, dict) else None


def record_build(build_dir: Path, platforms: list[Platform], inputs: str | None = None) -> None:
    """Record ``build_dir``'s outputs as the build for ``platforms`` of ``inputs`` (a digest taken
    before building; by default the present inputs'), so that ``up_to_date`` holds until an
    input or output changes, or other platforms are asked for."""
    build_dir = Path(build_dir)
    record = _record(build_dir, platforms, inputs if inputs is not None else _inputs_digest(platforms))
    write_atomically(build_dir / BUILD_STAMP, json.dumps(record, indent=1).encode())


def requested_platforms(build_dir: Path, names: Iterable[str] | None = None) -> list[Platform]:
    """The platforms a build into ``build_dir`` makes: those ``names`` asks for (as
    ``selected_platforms`` reads them); by default this machine's, and every other one the
    folder's last build made that this machine can still build (a rebuild drops none)."""
    if names is not None:
        return selected_platforms(names)
    recorded = _recorded(build_dir) or {}
    made_before = set(recorded.get("platforms", ()))
    own = selected_platforms()
    return [p for p in available_platforms()[0] if p in own or p.name in made_before]


def up_to_date(build_dir: Path = DEFAULT_BUILD_DIR, platforms: Iterable[str] | None = None) -> bool:
    """Whether ``build_dir`` holds a build of the present inputs for the platforms asked for
    (``requested_platforms``), every output as that build wrote it (a file changed or removed
    since is built again)."""
    recorded = _recorded(build_dir)
    if recorded is None or not all(path.is_file() for path in _outputs(Path(build_dir))):
        return False
    chosen = requested_platforms(build_dir, platforms)
    return recorded == _record(Path(build_dir), chosen, _inputs_digest(chosen))


def carried_platforms(fmu: Path) -> list[str]:
    """The platforms ``fmu`` has binaries for, read from it."""
    with zipfile.ZipFile(fmu) as archive:
        return platforms_in(archive.namelist())


def platforms_summary(build_dir: Path) -> list[str]:
    """What the FMUs of each .ssp in ``build_dir`` carry (read from them), and how to add each
    platform they lack."""
    build_dir = Path(build_dir)
    lines, carried = [], {}
    for ssp, folder in FMU_FOLDERS.items():
        carried[folder] = set.intersection(*(set(carried_platforms(build_dir / folder / block.fmu_name))
                                             for block in BLOCKS))
        lines.append(f"{ssp}: its FMUs ({folder}/) carry binaries for {', '.join(sorted(carried[folder]))}")
    platforms, missing = available_platforms()
    addable = [p for p in platforms if p.name not in carried["fmus"]]
    if addable:
        command = ["phantom-cosim", "build", "--platforms", "all"]
        if build_dir != DEFAULT_BUILD_DIR:
            command += ["--build-dir", str(build_dir)]
        first_uses = [f"{p.name}: {p.toolchains[0].first_use}" for p in addable if p.toolchains[0].first_use]
        lines.append(f"the FMUs carry no binary for {', '.join(p.name for p in addable)} yet: '{shlex.join(command)}' "
                     "adds them" + (f" ({'; '.join(first_uses)})" if first_uses else ""))
    if missing:
        lines.append("the FMUs carry no binary for " + "; ".join(f"{name} ({how})" for name, how in missing.items()))
    return lines


def build_all(build_dir: Path = DEFAULT_BUILD_DIR, force: bool = True,
              notify: Callable[[str], None] | None = None, platforms: Iterable[str] | None = None) -> Path:
    """Build the FMUs of both flavours and their .ssp files (PhantomCosim.ssp, returned, and
    PhantomCosimNative.ssp beside it), and the Python-free FMUs as FMI 3.0 FMUs (``fmi3/``) with
    theirs (PhantomCosimFmi3.ssp), with binaries for ``platforms`` (``requested_platforms``: by
    default this machine's and those the folder's last build made); with force=False only when
    not ``up_to_date``. ``notify`` hears of each stage, and at the end what the FMUs carry."""
    build_dir = Path(build_dir)
    target = build_dir / SSP_NAME
    if not force and up_to_date(build_dir, platforms):
        return target
    if build_dir.exists() and not build_dir.is_dir():
        raise BuildError(f"the build folder {build_dir} is a file: give another --build-dir")
    start = time.monotonic()
    chosen = requested_platforms(build_dir, platforms)
    try:
        inputs = _inputs_digest(chosen)
        if notify:
            notify(f"building into {build_dir}: 3 FMUs in 3 flavours with binaries for "
                   f"{', '.join(p.name for p in chosen)}, and an .ssp of each flavour ({BUILD_TIME}; "
                   "later builds reuse every binary whose sources are unchanged)")
        (build_dir / BUILD_STAMP).unlink(missing_ok=True)
        fmus = build_fmus(build_dir, notify, chosen)
        build_ssp(build_dir, build_native_fmus(build_dir, fmus, progress=notify), NATIVE_SSP_NAME)
        build_ssp(build_dir, build_native_fmus(build_dir, fmus, "3.0", notify), FMI3_SSP_NAME)
        built = build_ssp(build_dir, fmus)
        record_build(build_dir, chosen, inputs)
    except (OSError, OutputError, CompilerError) as error:
        raise BuildError(f"cannot build into {build_dir}: {error}") from None
    if notify:
        notify(f"built in {time.monotonic() - start:.0f} s: {', '.join(SSP_NAMES)}")
        for line in platforms_summary(build_dir):
            notify(line)
    return built
