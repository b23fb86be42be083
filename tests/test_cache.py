"""Archives unpacked once per content, and .ssp files read once per content."""

import os
import time
import zipfile
from pathlib import Path

import pytest

from phantom_cosim import cache
from phantom_cosim.master.ssp import load_system


def make_zip(path, text):
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("folder/file.txt", text)
    return path


@pytest.fixture
def cache_root(tmp_path, monkeypatch):
    monkeypatch.setenv("PHANTOM_COSIM_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def test_an_archive_is_unpacked_once_and_a_changed_one_again(tmp_path, cache_root):
    archive = make_zip(tmp_path / "a.zip", "one")
    first = cache.unpacked(archive)
    assert (first / "folder" / "file.txt").read_text() == "one"
    inode = (first / "folder" / "file.txt").stat().st_ino
    assert cache.unpacked(archive) == first
    assert (first / "folder" / "file.txt").stat().st_ino == inode  # not unpacked again
    time.sleep(0.01)
    make_zip(archive, "two")  # same name, new content
    second = cache.unpacked(archive)
    assert second != first and (second / "folder" / "file.txt").read_text() == "two"
    assert (first / "folder" / "file.txt").read_text() == "one"  # a run may still use it


def test_the_least_recently_used_idle_folders_are_removed(tmp_path, cache_root, monkeypatch):
    monkeypatch.setattr(cache, "MAX_ENTRIES", 2)
    folders = [cache.unpacked(make_zip(tmp_path / f"{i}.zip", str(i))) for i in range(3)]
    assert all(f.is_dir() for f in folders)  # all recently used: none removed yet
    old = time.time() - 2 * cache.IDLE_BEFORE_REMOVAL
    os.utime(folders[0], (old, old))
    os.utime(folders[1], (old + 1, old + 1))
    cache.unpacked(make_zip(tmp_path / "3.zip", "3"))
    assert not folders[0].exists() and not folders[1].exists() and folders[2].is_dir()


def test_a_system_read_before_is_a_copy_of_its_own(ssp, tmp_path):
    first = load_system(ssp)
    first.components["plant"].bindings["ma"] = 1.0
    second = load_system(ssp)
    assert second.components["plant"].bindings.get("ma") != 1.0
    copy = tmp_path / "same.ssp"
    copy.write_bytes(ssp.read_bytes())
    third = load_system(copy)
    assert third.ssp_path == copy and third.unzip_dir == second.unzip_dir


def test_a_run_after_the_cache_lost_its_folders_unpacks_them_again(ssp, tmp_path, monkeypatch):
    import shutil

    from phantom_cosim.master.run import simulate

    monkeypatch.setenv("PHANTOM_COSIM_CACHE", str(tmp_path / "cache"))
    first = simulate(ssp, stop_time=0.05)
    shutil.rmtree(tmp_path / "cache")  # someone cleared the cache between two runs
    again = simulate(ssp, stop_time=0.05)
    assert (again.data == first.data).all()
    assert any((tmp_path / "cache" / "unpacked").iterdir())


def test_stored_bytes_are_written_once_and_old_files_removed(tmp_path, cache_root, monkeypatch):
    monkeypatch.setattr(cache, "MAX_ENTRIES", 1)
    first = cache.stored(b"one", ".ssp")
    inode = first.stat().st_ino
    assert cache.stored(b"one", ".ssp") == first and first.stat().st_ino == inode  # not written again
    old = time.time() - 2 * cache.IDLE_BEFORE_REMOVAL
    os.utime(first, (old, old))
    second = cache.stored(b"two", ".ssp")
    assert second.read_bytes() == b"two" and not first.exists()


def test_files_written_whole_get_the_mode_of_any_other_file(tmp_path):
    """write_atomically's temporary file is made 0600 by mkstemp; what it writes must get the
    mode a plain file gets (the umask's), as results.csv and the plots do."""
    from phantom_cosim.outputs import write_atomically

    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    written = tmp_path / "metrics.json"
    write_atomically(written, "{}")
    assert written.stat().st_mode & 0o777 == plain.stat().st_mode & 0o777 != 0o600


@pytest.mark.parametrize("stop", [KeyboardInterrupt, OSError(28, "No space left on device")])
def test_a_file_whose_writing_is_stopped_leaves_no_temporary_file_and_keeps_the_old_one(tmp_path, monkeypatch, stop):
    """A second Ctrl-C or a full disk while a file is written: the earlier file stays whole, and
    no .partial file is left beside it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from phantom_cosim import outputs

    (tmp_path / "metrics.json").write_text("earlier")
    (tmp_path / "plot.png").write_text("earlier")

    def stopped(*args, **kwargs):
        raise stop
    monkeypatch.setattr(outputs.os, "fchmod", stopped)
    figure = plt.figure()
    monkeypatch.setattr(figure, "savefig", lambda path, **kwargs: (Path(path).write_bytes(b"half"), stopped()))
    for write in (lambda: outputs.write_atomically(tmp_path / "metrics.json", "{}"),
                  lambda: outputs.save_figure(figure, tmp_path / "plot.png", dpi=50)):
        with pytest.raises(KeyboardInterrupt if stop is KeyboardInterrupt else outputs.OutputError):
            write()
    plt.close(figure)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json", "plot.png"]
    assert {p.read_text() for p in tmp_path.iterdir()} == {"earlier"}


def test_a_folder_that_lost_a_file_is_unpacked_again(tmp_path, cache_root):
    archive = make_zip(tmp_path / "a.zip", "one")
    folder = cache.unpacked(archive)
    (folder / "folder" / "file.txt").unlink()
    assert cache.unpacked(archive) == folder
    assert (folder / "folder" / "file.txt").read_text() == "one"


def test_a_zip_bomb_is_refused_before_anything_is_written(tmp_path, cache_root):
    """200 MiB of zeros packed into a few hundred KB: more than 100 times its size past 64 MiB."""
    bomb = tmp_path / "bomb.ssp"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        with archive.open("zeros.bin", "w", force_zip64=True) as member:
            for _ in range(200):
                member.write(bytes(1 << 20))
    assert bomb.stat().st_size < 1 << 20
    with pytest.raises(cache.ArchiveError, match=r"bomb.ssp would unpack to 200 MiB, \d+ times its packed size: "
                                                 r"refused as a likely zip bomb"):
        cache.unpacked(bomb)
    assert not (cache_root / "unpacked").exists() or not any((cache_root / "unpacked").iterdir())


def test_an_fmu_member_with_a_bad_crc_is_named_when_the_ssp_is_read(ssp, tmp_path):
    """One byte of a stored member changed: the FMU is refused at load, not at t = 0."""
    from fmpy import read_model_description

    from helpers import edited_ssp
    from phantom_cosim.master.ssp import SystemDescriptionError

    def damaged_fmu(data: bytes) -> bytes:
        source = tmp_path / "plant.fmu"
        source.write_bytes(data)
        damaged = tmp_path / "damaged.fmu"
        with zipfile.ZipFile(source) as original, zipfile.ZipFile(damaged, "w") as copy:
            for item in original.infolist():
                copy.writestr(item.filename, original.read(item.filename), zipfile.ZIP_STORED)
        raw = bytearray(damaged.read_bytes())
        marker = raw.index(b"<!DOCTYPE html>")  # documentation/index.html, stored as it is
        raw[marker] ^= 0x20
        return bytes(raw)

    broken = edited_ssp(ssp, tmp_path / "broken.ssp", lambda name, data:
                        damaged_fmu(data) if name == "resources/PhantomPlant.fmu" else data)
    assert read_model_description(str(tmp_path / "plant.fmu")).guid  # the original was fine
    with pytest.raises(SystemDescriptionError, match=r"component plant: resources/PhantomPlant.fmu is damaged: "
                                                     r"its member documentation/index.html fails its CRC check"):
        load_system(broken)
