"""The digest that names an FMU's bundled package, checked when the FMU is instantiated.

Python keeps the first module it imported under a name: a process that loaded one FMU's
``phantom_cosim_<digest>`` runs that code for every FMU whose package has the name. Builds of
the same code share the name harmlessly; code edited inside an FMU after its build would run
or not depending on what the process loaded first, so an FMU whose files no longer hash to its
package's name is refused.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

BUNDLED_PREFIX = "phantom_cosim_"
DIGEST_DIGITS = 16


def bundle_digest(files: dict[str, bytes]) -> str:
    """16 hex digits of SHA-256 over the bundled names and contents."""
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + files[name] + b"\0")
    return digest.hexdigest()[:DIGEST_DIGITS]


def _bundled_files(folder: Path) -> dict[str, bytes]:
    """The package's files as the build wrote them (the bytecode Python caches beside them left out)."""
    return {file.relative_to(folder).as_posix(): file.read_bytes() for file in folder.rglob("*")
            if file.is_file() and "__pycache__" not in file.relative_to(folder).parts}


def edited_after_build(package: str, resources: str | None) -> str | None:
    """Why the FMU's bundled package ``package`` under ``resources`` is not the code its name
    stands for, or None (also for code that is not bundled: the installed project, a build)."""
    if resources is None or not package.startswith(BUNDLED_PREFIX):
        return None
    stated = package[len(BUNDLED_PREFIX):]
    found = bundle_digest(_bundled_files(Path(resources) / package))
    if found == stated:
        return None
    return (f"the code in resources/{package} was changed after the build (its files hash to {found}, not "
            f"{stated}): a process that loaded the original would run that instead; rebuild the FMU rather "
            "than edit its resources")
