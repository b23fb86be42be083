"""Build the three FMUs in both flavours, and an .ssp of each, into a build folder.

Each pythonfmu FMU (``fmus/``) bundles the pure model code and the FMU base class under
``resources/``, so it runs in any Python that has numpy, without this project installed. Its
Python-free twin (``native/``, :mod:`phantom_cosim.fmu.native`) has the same interface and
needs nothing but the C library.
"""

from __future__ import annotations

import sys
import tempfile
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..cache import cache_root
from ..compiler import CompilerError
from .binary import install_binary
from .bundle import RUNTIME_PARTS
from .docs import add_documentation
from .platforms import available_platforms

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


def build_block_fmu(scripts: list[Path], class_name: str, destination: Path) -> Path:
    """One FMU of a BlockSlave class defined in ``scripts[0]`` (which may import the other
    scripts), with the project's binaries for every platform this machine can build."""
    from fmpy import read_model_description
    from pythonfmu import FmuBuilder

    path = Path(FmuBuilder.build_FMU(scripts[0], dest=destination, project_files=scripts[1:],
                                     needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True))
    install_binary(path, scripts, class_name, read_model_description(str(path)).guid)
    return path


def build_fmus(build_dir: Path = DEFAULT_BUILD_DIR) -> dict[str, Path]:
    """Build every FMU into ``build_dir/fmus``; returns component name -> FMU path."""
    missing = [str(block.script) for block in BLOCKS if not block.script.is_file()]
    if missing:
        raise BuildError(f"FMU scripts not found: {', '.join(missing)} (they come with a source checkout "
                         "or with 'pip install' of the project, under <prefix>/share/phantom-cosim)")
    fmu_dir = Path(build_dir) / "fmus"
    fmu_dir.mkdir(parents=True, exist_ok=True)
    built = {}
    with tempfile.TemporaryDirectory(prefix="phantom_cosim_docs_") as work:
        for block in BLOCKS:
            path = build_block_fmu([block.script], block.model, fmu_dir / block.fmu_name)
            add_documentation(path, block.model, block.script.parent / "cross-check", Path(work))
            built[block.component] = path
    return built


def build_native_fmus(build_dir: Path, fmus: dict[str, Path], fmi_version: str = "2.0") -> dict[str, Path]:
    """The Python-free twins of the built FMUs ``fmus`` into ``build_dir/native`` (FMI 2.0) or
    ``build_dir/fmi3`` (FMI 3.0)."""
    from .native.build import build_native_fmu

    folder = Path(build_dir) / ("native" if fmi_version == "2.0" else "fmi3")
    return {block.component: build_native_fmu(fmus[block.component], block.component, block.script, block.model,
                                              folder / block.fmu_name, fmi_version)
            for block in BLOCKS}


def build_ssp(build_dir: Path, fmus: dict[str, Path], name: str = SSP_NAME) -> Path:
    """Pack ``ssp/`` (SSD and .ssv files) and the built FMUs into ``build_dir/name``."""
    ssd = SSP_SOURCE_DIR / "SystemStructure.ssd"
    if not ssd.is_file():
        raise BuildError(f"system description not found: {ssd}")
    target = Path(build_dir) / name
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(SSP_SOURCE_DIR.rglob("*")):
            if path.is_file():
                archive.write(path, path.relative_to(SSP_SOURCE_DIR).as_posix())
        for fmu in fmus.values():
            archive.write(fmu, f"resources/{fmu.name}")
    return target


def _sources() -> list[Path]:
    """Every file a build output depends on: bundled code, FMU scripts, references, SSP, builder."""
    roots = [PACKAGE_DIR / part for part in (*RUNTIME_PARTS, "fmu")] + [FMU_SOURCE_DIR, SSP_SOURCE_DIR]
    files = [path for root in roots for path in ([root] if root.is_file() else root.rglob("*"))
             if path.is_file() and "__pycache__" not in path.parts]
    return files + [PACKAGE_DIR / "__init__.py"]


def missing_platforms() -> str | None:
    """Which platforms' binaries this machine cannot build, and how to get each; None if none."""
    _, missing = available_platforms()
    if not missing:
        return None
    return "the FMUs carry no binary for " + "; ".join(f"{name} ({how})" for name, how in missing.items())


def build_all(build_dir: Path = DEFAULT_BUILD_DIR, force: bool = True,
              notify: Callable[[str], None] | None = None) -> Path:
    """Build the FMUs of both flavours and their .ssp files (PhantomCosim.ssp, returned, and
    PhantomCosimNative.ssp beside it), and the Python-free FMUs as FMI 3.0 FMUs (``fmi3/``) with
    theirs (PhantomCosimFmi3.ssp); with force=False only when missing or older than a source.
    ``notify`` hears of the platforms left out when it builds."""
    target = Path(build_dir) / SSP_NAME
    outputs = [target, Path(build_dir) / NATIVE_SSP_NAME, Path(build_dir) / FMI3_SSP_NAME]
    if not force and all(path.is_file() for path in outputs):
        newest_source = max(path.stat().st_mtime for path in _sources())
        if min(path.stat().st_mtime for path in outputs) >= newest_source:
            return target
    if Path(build_dir).exists() and not Path(build_dir).is_dir():
        raise BuildError(f"the build folder {build_dir} is a file: give another --build-dir")
    try:
        fmus = build_fmus(build_dir)
        build_ssp(build_dir, build_native_fmus(build_dir, fmus), NATIVE_SSP_NAME)
        build_ssp(build_dir, build_native_fmus(build_dir, fmus, "3.0"), FMI3_SSP_NAME)
        built = build_ssp(build_dir, fmus)
    except (OSError, CompilerError) as error:
        raise BuildError(f"cannot build into {build_dir}: {error}") from None
    note = missing_platforms()
    if note and notify:
        notify(note)
    return built
