"""The output folder of a run, sweep or tuning: checked first, used by one process at a time,
and written so that every file at its final name is whole.

A file is written under a temporary name in the same folder and renamed into place, so an
interruption, a full disk or a concurrent reader never sees it cut. The lock is an
``fcntl.flock`` on ``.phantom-cosim.lock`` that holds the owner's process id and command.
"""

from __future__ import annotations

import errno
import fcntl
import os
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

LOCK_NAME = ".phantom-cosim.lock"


class OutputError(RuntimeError):
    """An output could not be written (the folder is a file or read-only, the disk is full)."""


class FolderInUse(OutputError):
    """Another process is using the output folder."""


def existing_ancestor(folder: Path) -> Path:
    """``folder`` itself if it exists, else the nearest folder above it that does."""
    folder = Path(folder)
    while not folder.exists():
        folder = folder.parent
    return folder


def check_folder(folder: Path) -> None:
    """Refuse ``folder`` when it is a file, or when it (or, if it does not exist yet, the
    folder it would be created in) is not writable or not on a file system that stores files.
    Creates nothing."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"output folder {folder} exists and is not a folder")
    existing = existing_ancestor(folder)
    if not existing.is_dir():
        raise OutputError(f"output folder {folder} cannot be created: {existing} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise OutputError(f"output folder {folder} is not writable" if existing == folder
                          else f"output folder {folder} cannot be created: {existing} is not writable")
    if os.statvfs(existing).f_blocks == 0:
        raise OutputError(f"output folder {folder} is on a file system that stores no files ({existing} is on "
                          "one the kernel makes, as /proc and /sys are): choose a folder on a disk")


def prepare_folder(folder: Path) -> Path:
    """Check ``folder`` (see :func:`check_folder`) and create it."""
    check_folder(folder)
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"cannot create output folder {folder}: {error.strerror}") from None
    return Path(folder)


class FolderLock:
    """Exclusive use of an output folder while the lock is held (a context manager)."""

    def __init__(self, folder: Path):
        self.path = Path(folder) / LOCK_NAME
        self._stream = None

    def __enter__(self) -> FolderLock:
        # The file is removed when the lock is released; a process that opened it just before
        # may then hold a lock on a removed file: it checks the name still leads to its file.
        while True:
            try:
                stream = open(self.path, "a+", encoding="utf-8")
            except OSError as error:
                raise OutputError(f"cannot create the lock file {self.path}: {error.strerror}") from None
            try:
                fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as error:
                if error.errno not in (errno.EWOULDBLOCK, errno.EACCES):
                    raise
                stream.seek(0)
                owner = stream.read().strip() or "another process"
                stream.close()
                raise FolderInUse(f"output folder {self.path.parent} is in use by {owner}; wait for it to "
                                  "finish or choose another folder") from None
            try:
                current = os.stat(self.path).st_ino
            except FileNotFoundError:
                current = None
            if current == os.fstat(stream.fileno()).st_ino:
                break
            stream.close()  # released and removed meanwhile: take the new one
        stream.seek(0)
        stream.truncate()
        stream.write(f"process {os.getpid()} ({' '.join(os.path.basename(a) for a in sys.argv[:2])})\n")
        stream.flush()
        self._stream = stream
        return self

    def __exit__(self, *exc_info) -> None:
        if self._stream is not None:
            self.path.unlink(missing_ok=True)  # while still held: no stale lock file stays behind
            self._stream.close()
            self._stream = None


def _read_umask() -> int:
    mask = os.umask(0)  # the only way to read it is to set it: done once, at import
    os.umask(mask)
    return mask


_UMASK = _read_umask()


@contextmanager
def replacing(path: Path, temporary: Path):
    """Write ``temporary`` inside the block, then rename it to ``path``; whatever stops the
    writing (an OSError, a second Ctrl-C) takes the temporary file away with it."""
    try:
        yield temporary
        os.replace(temporary, path)
    except OSError as error:
        temporary.unlink(missing_ok=True)
        raise OutputError(f"cannot write {path}: {error.strerror or error}") from None
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_atomically(path: Path, data: bytes | str) -> None:
    """Write ``path`` whole or not at all: a temporary name of this writer's own, then a rename
    (so processes writing the same file at once each rename a whole one)."""
    path = Path(path)
    try:
        descriptor, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    except OSError as error:
        raise OutputError(f"cannot write {path}: {error.strerror or error}") from None
    with replacing(path, Path(name)), os.fdopen(descriptor, "wb") as stream:
        stream.write(data.encode("utf-8") if isinstance(data, str) else data)
        # mkstemp makes the file 0600; the file gets the mode any other file gets (the umask's).
        os.fchmod(stream.fileno(), 0o666 & ~_UMASK)


def append_whole(stream, data: bytes, path: Path, kept: str) -> None:
    """Append ``data`` (a whole line) to ``stream``, a file of ``path`` opened unbuffered
    (``open(path, "ab", buffering=0)``, so that a failed write leaves nothing to flush), or, when
    the disk is full, cut the file back to what it held and raise OutputError saying what is
    ``kept``."""
    before = stream.tell()
    try:
        view = memoryview(data)
        while view:
            view = view[stream.write(view):]
    except OSError as error:
        stream.truncate(before)
        raise OutputError(f"cannot write {path}: {error.strerror or error} ({kept})") from None


def save_figure(figure, path: Path, dpi: int) -> Path:
    """A matplotlib figure as a PNG at ``path``, whole or not at all."""
    path = Path(path)
    with replacing(path, path.with_name(f".{path.name}.partial")) as temporary:
        figure.savefig(temporary, dpi=dpi, format="png")
    return path
