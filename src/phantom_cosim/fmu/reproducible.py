"""What makes two builds of the same sources the same bytes (https://reproducible-builds.org):
archives with their entries in name order, each stamped with one fixed time and mode; names
(GUIDs, instantiation tokens) derived from the content; and the one date a build records, the
model description's ``generationDateAndTime`` (and the zip entries' time), taken from
``SOURCE_DATE_EPOCH`` when it is set; otherwise, in a git checkout, from the last commit of the
files an FMU is built from (as reproducible-builds.org recommends: the same commit gives the same
date wherever it is built); otherwise left out (the attribute is optional in FMI 2.0 and 3.0).
"""

from __future__ import annotations

import functools
import hashlib
import io
import os
import subprocess
import time
import uuid
import zipfile
from pathlib import Path

from ..outputs import write_atomically

ZIP_EPOCH = 315532800  # 1980-01-01T00:00:00Z, the earliest time a zip entry can hold
ENTRY_MODE = 0o644 << 16  # rw-r--r--, in the high bits of a zip entry's external attributes
CONTENT_NAMESPACE = uuid.UUID("0d6f1f2e-3c8a-5b7e-9f41-6a2d8c5e7b13")
LAST_ZIP_TIME = 4354819199  # 2107-12-31T23:59:59Z, the latest time a zip entry can hold


class SourceDateEpochError(ValueError):
    """SOURCE_DATE_EPOCH is set to something that is not a date a build can record."""


# The checkout's files an FMU is built from (fmu/build.py's inputs inside the checkout).
CHECKOUT = Path(__file__).resolve().parents[3]
DATED_SOURCES = ("src/phantom_cosim/__init__.py", "src/phantom_cosim/naming.py", "src/phantom_cosim/runtime",
                 "src/phantom_cosim/model", "src/phantom_cosim/fmu", "fmus", "ssp")


@functools.lru_cache(maxsize=1)
def last_commit_epoch() -> int | None:
    """The commit time of the last commit that changed DATED_SOURCES, None outside a git checkout
    (an installed package) or without git."""
    try:
        completed = subprocess.run(["git", "-C", str(CHECKOUT), "log", "-1", "--format=%ct", "--", *DATED_SOURCES],
                                   capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    text = completed.stdout.strip()
    return int(text) if completed.returncode == 0 and text.isdigit() else None


def source_date_epoch() -> int | None:
    """The date a build records (seconds since 1970-01-01 UTC): SOURCE_DATE_EPOCH, else the last
    commit of the FMUs' sources, else None; SourceDateEpochError when SOURCE_DATE_EPOCH is malformed."""
    text = os.environ.get("SOURCE_DATE_EPOCH")
    if text is None or text == "":
        return last_commit_epoch()
    # isascii: str.isdigit also takes digits int() refuses, such as '²'
    if not (text.isascii() and text.isdigit()) or int(text) > LAST_ZIP_TIME:
        raise SourceDateEpochError(
            f"SOURCE_DATE_EPOCH={text!r} is not a number of seconds since 1970-01-01 UTC from 0 to "
            f"{LAST_ZIP_TIME} (2107-12-31, the latest a zip entry holds): a non-negative integer, "
            "e.g. the last commit's: git log -1 --format=%ct")
    return int(text)


def generation_date_and_time() -> str | None:
    """The model description's generationDateAndTime: :func:`source_date_epoch` in UTC, or None (left out)."""
    epoch = source_date_epoch()
    return None if epoch is None else time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(epoch))


def _entry_time() -> tuple[int, int, int, int, int, int]:
    epoch = source_date_epoch()
    return time.gmtime(ZIP_EPOCH if epoch is None else max(epoch, ZIP_EPOCH))[:6]


def content_uuid(*parts: bytes) -> str:
    """A UUID that names ``parts``: the same for the same bytes, another for any change."""
    digest = hashlib.sha256()
    for part in parts:
        digest.update(len(part).to_bytes(8, "little") + part)
    return str(uuid.uuid5(CONTENT_NAMESPACE, digest.hexdigest()))


def read_zip(path: Path) -> dict[str, bytes]:
    """The files of zip ``path`` by name (folders, which a zip need not list, left out)."""
    with zipfile.ZipFile(path) as archive:
        return {item.filename: archive.read(item) for item in archive.infolist() if not item.is_dir()}


def write_zip(target: Path, entries: dict[str, bytes]) -> Path:
    """Zip ``entries`` (name -> bytes) into ``target``, the same bytes for the same entries:
    in name order, each with the same time and mode; written whole or not at all."""
    target.parent.mkdir(parents=True, exist_ok=True)
    date_time = _entry_time()
    packed = io.BytesIO()
    with zipfile.ZipFile(packed, "w", zipfile.ZIP_DEFLATED) as archive:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = 3  # Unix, whatever the building system: the mode bits mean the same
            info.external_attr = ENTRY_MODE
            archive.writestr(info, entries[name])
    write_atomically(target, packed.getvalue())
    return target
