"""The code an FMU carries for the project's binary: the FMU runtime, the model and the FMU's
scripts, as one package named after a digest of that code.

Python keeps the first module it imported under a name, so code bundled under a shared name
(``phantom_cosim``, ``phantom_plant``, ``pythonfmu``) would run the installed project's copy in
the master's process, the first build's copy after a rebuild, and would shadow the project (or
the host's pythonfmu) in a host that loads an FMU first. Under ``phantom_cosim_<digest>`` any
number of builds and the installed project coexist; builds of the same code share one name,
which is harmless. The scripts, the runtime and pythonfmu import each other by absolute names
(``phantom_cosim.runtime``, ``phantom_plant``, ``pythonfmu``); here those imports become
relative ones inside the stamped package, which carries the building pythonfmu's slave side.
"""

from __future__ import annotations

import ast
from pathlib import Path

from .. import __version__
from ..runtime.integrity import BUNDLED_PREFIX, bundle_digest

PACKAGE_DIR = Path(__file__).resolve().parent.parent  # the project's package, phantom_cosim
# The parts of the project an FMU needs at run time (no master, no CLI, no fmpy).
RUNTIME_PARTS = ("naming.py", "runtime", "model")
PROJECT_PACKAGE = "phantom_cosim"


class BundleError(RuntimeError):
    """An FMU script imports something the FMU cannot carry."""


CARRIED = {Path(part).stem for part in RUNTIME_PARTS}
# pythonfmu's modules an FMU runs (not its command line, CSV builder or deployment tools).
PYTHONFMU_LEFT_OUT = ("__main__.py", "csvbuilder.py", "deploy.py")


def _relative_imports(source: str, depth: int, local: set[str], where: str) -> str:
    """``source`` with every ``from phantom_cosim.X import ...`` and ``from <script> import ...``
    made relative to the root of the bundled package, from a module ``depth`` folders below it.
    Line numbers stay (a traceback names the source's lines)."""
    tree = ast.parse(source, where)
    data = source.encode("utf-8")  # the parser's columns count UTF-8 bytes
    lines = data.splitlines(keepends=True)
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line))
    edits = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots = [alias.name.split(".")[0] for alias in node.names]
            if PROJECT_PACKAGE in roots or "pythonfmu" in roots or local.intersection(roots):
                raise BundleError(f"{where}, line {node.lineno}: write 'from ... import ...' for the "
                                  "project's modules: a plain 'import' cannot be made relative")
        if not isinstance(node, ast.ImportFrom) or node.level or node.module is None:
            continue
        root, _, rest = node.module.partition(".")
        if root == "pythonfmu":
            module = node.module
        elif root == PROJECT_PACKAGE:
            if rest and rest.split(".")[0] not in CARRIED:
                raise BundleError(f"{where}, line {node.lineno}: {node.module} is not carried by an FMU "
                                  f"(only {', '.join(RUNTIME_PARTS)} and the FMU's scripts are)")
            module = rest or None
        elif root in local:
            module = node.module
        else:
            continue
        relative = ast.ImportFrom(module=module, names=node.names, level=depth + 1)
        start = offsets[node.lineno - 1] + node.col_offset
        end = offsets[node.end_lineno - 1] + node.end_col_offset
        edits.append((start, end, (ast.unparse(relative) + "\n" * (node.end_lineno - node.lineno)).encode()))
    for start, end, text in sorted(edits, reverse=True):
        data = data[:start] + text + data[end:]
    return data.decode("utf-8")


def bundle_files(scripts: list[Path]) -> dict[str, bytes]:
    """Relative path inside the bundled package -> contents: the runtime, the model, pythonfmu's
    slave side, the scripts (each at the package's root) and an ``__init__.py`` saying what it is."""
    import pythonfmu

    local = {script.stem for script in scripts}
    sources: dict[str, str] = {}
    for file in sorted(Path(pythonfmu.__file__).parent.glob("*.py")):
        if file.name not in PYTHONFMU_LEFT_OUT:
            sources[f"pythonfmu/{file.name}"] = file.read_text(encoding="utf-8")
    for part in RUNTIME_PARTS:
        path = PACKAGE_DIR / part
        for file in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            sources[file.relative_to(PACKAGE_DIR).as_posix()] = file.read_text(encoding="utf-8")
    for script in scripts:
        sources[script.name] = script.read_text(encoding="utf-8")
    files = {"__init__.py": (f'"""phantom-cosim {__version__}: the FMU runtime, the model and this FMU\'s '
                             'scripts, bundled under a name of their own."""\n').encode()}
    for name, source in sources.items():
        files[name] = _relative_imports(source, name.count("/"), local, name).encode("utf-8")
    return files


def package_name(files: dict[str, bytes]) -> str:
    """``phantom_cosim_<digest>``, the digest over the bundled names and contents (checked at
    instantiation: runtime/integrity.py)."""
    return f"{BUNDLED_PREFIX}{bundle_digest(files)}"
