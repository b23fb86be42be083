"""Archives (.ssp, .fmu) unpacked once per content, and files received as bytes (a
worker's .ssp) stored once per content, in the user's cache.

An entry is named by the SHA-256 of its content, so an unchanged file is never unpacked or
written twice and a changed one never reuses a stale entry. An entry is complete or absent:
it is made beside its final name and renamed into place. Each part of the cache keeps its
MAX_ENTRIES most recently used entries; older ones go once nobody has used them for
IDLE_BEFORE_REMOVAL. Set PHANTOM_COSIM_CACHE to put the cache elsewhere; deleting it is
always safe.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
import zipfile
from collections.abc import Callable
from pathlib import Path

MAX_ENTRIES = 64
IDLE_BEFORE_REMOVAL = 600.0  # s: a folder this recently used may still be read by a run

# (path, inode, size, mtime_ns, ctime_ns) -> SHA-256; any write to the file changes its ctime
_digests: dict[tuple[int, int, int, int, int], str] = {}


def cache_root() -> Path:
    """PHANTOM_COSIM_CACHE, else $XDG_CACHE_HOME/phantom-cosim, else ~/.cache/phantom-cosim."""
    configured = os.environ.get("PHANTOM_COSIM_CACHE")
    if configured:
        return Path(configured)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "phantom-cosim"


def unusable_root() -> str | None:
    """Why the cache folder cannot be used (made if missing, and written in), or None."""
    root = cache_root()
    named = f"PHANTOM_COSIM_CACHE={root}" if os.environ.get("PHANTOM_COSIM_CACHE") else f"the cache folder {root}"
    if root.exists() and not root.is_dir():
        return f"{named} is a file, not a folder: point PHANTOM_COSIM_CACHE at a folder this user may write"
    try:
        root.mkdir(parents=True, exist_ok=True)
        os.rmdir(tempfile.mkdtemp(prefix=".probe-", dir=root))
    except OSError as error:
        return (f"{named} cannot be used ({error.strerror or error}): point PHANTOM_COSIM_CACHE at a folder "
                "this user may write")
    return None


def file_digest(path: Path) -> str:
    """SHA-256 of a file, remembered for this process while the file is not written to."""
    info = path.stat()  # the file itself by its device and inode, whatever path names it
    key = (info.st_dev, info.st_ino, info.st_size, info.st_mtime_ns, info.st_ctime_ns)
    digest = _digests.get(key)
    if digest is None:
        digest_of = hashlib.sha256()
        with open(path, "rb") as stream:
            for block in iter(lambda: stream.read(1 << 20), b""):
                digest_of.update(block)
        digest = digest_of.hexdigest()
        _digests[key] = digest
    return digest


def made_once(folder: Path, fill: Callable[[Path], None], complete: Callable[[Path], bool] = Path.is_dir) -> Path:
    """``folder``, made by ``fill(work)`` in a folder beside it and renamed into place unless it
    exists and is ``complete`` (then only marked recently used; an incomplete one, with a file
    deleted inside it say, is made again); whoever renames first wins."""
    if folder.is_dir():
        if complete(folder):
            os.utime(folder)  # marks it recently used
            return folder
        shutil.rmtree(folder, ignore_errors=True)
    folder.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix=f".{folder.name[:40]}-", dir=folder.parent))
    try:
        fill(work)
        try:
            os.rename(work, folder)
        except OSError:
            if not folder.is_dir():  # not another process that got there first
                raise
    finally:
        shutil.rmtree(work, ignore_errors=True)
    _remove_least_recently_used(folder.parent)
    return folder


# An archive unpacked into the cache may not grow past these: a zip bomb (a few MB that unpack
# to GB) is refused before anything is written.
MAX_UNPACKED_BYTES = 1 << 30
MAX_RATIO_ABOVE = (100, 64 << 20)  # unpacked / packed at most 100 once past 64 MiB


class ArchiveError(ValueError):
    """An archive that cannot, or may not, be unpacked into the cache."""


def check_archive(archive: Path) -> list[zipfile.ZipInfo]:
    """The members of zip ``archive``, refused (ArchiveError) if they would unpack too large."""
    with zipfile.ZipFile(archive) as source:
        members = source.infolist()
    unpacked_size = sum(member.file_size for member in members)
    packed_size = max(1, sum(member.compress_size for member in members))
    ratio, above = MAX_RATIO_ABOVE
    if unpacked_size > MAX_UNPACKED_BYTES or (unpacked_size > above and unpacked_size > ratio * packed_size):
        raise ArchiveError(
            f"{archive.name} would unpack to {unpacked_size / 2**20:.0f} MiB, {unpacked_size / packed_size:.0f} "
            f"times its packed size: refused as a likely zip bomb (at most {MAX_UNPACKED_BYTES >> 20} MiB, and "
            f"at most {ratio} times the packed size past {above >> 20} MiB)")
    return members


# SHA-256 of an archive -> its members, checked (check_archive): read once per content.
_members: dict[str, list[zipfile.ZipInfo]] = {}


def unpacked(archive) -> Path:
    """The folder holding the unpacked contents of zip ``archive`` (made on first use, and again
    when a file of it went missing)."""
    archive = Path(archive)
    digest = file_digest(archive)
    members = _members.get(digest)
    if members is None:
        members = _members[digest] = check_archive(archive)

    def extract(work: Path) -> None:
        try:
            with zipfile.ZipFile(archive) as source:
                source.extractall(work)
        except zipfile.BadZipFile as error:
            raise ArchiveError(f"{archive.name} is damaged: {error}") from None
        except OSError as error:
            raise ArchiveError(f"{archive.name} cannot be unpacked into the cache {work.parent} ({error.strerror}); "
                               "set PHANTOM_COSIM_CACHE to a folder with room") from None

    def complete(folder: Path) -> bool:
        # os.path on strings: a run of a sweep or tuning worker checks its .ssp's folder each time,
        # and pathlib's joins took 0.2 ms of it
        root = str(folder)
        return all(os.path.isdir(os.path.join(root, member.filename)) if member.is_dir()
                   else os.path.isfile(os.path.join(root, member.filename)) for member in members)

    return made_once(cache_root() / "unpacked" / digest, extract, complete)


def stored(data: bytes, suffix: str) -> Path:
    """A file in the cache holding ``data`` (written on first use)."""
    path = cache_root() / "received" / f"{hashlib.sha256(data).hexdigest()}{suffix}"
    if path.is_file():
        os.utime(path)
        return path
    from .outputs import write_atomically

    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomically(path, data)
    _remove_least_recently_used(path.parent)
    return path


def _remove_least_recently_used(parent: Path) -> None:
    entries = []
    for entry in parent.iterdir():
        try:
            entries.append((entry.stat().st_mtime, entry))
        except FileNotFoundError:
            continue  # removed by another process meanwhile
    entries.sort(reverse=True)
    now = time.time()
    for used, entry in entries[MAX_ENTRIES:]:
        if now - used > IDLE_BEFORE_REMOVAL:
            if entry.is_dir():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                entry.unlink(missing_ok=True)
