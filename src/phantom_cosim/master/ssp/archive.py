"""The .ssp as an archive: a zip whose members all stay inside its folder, and the XML files in it."""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree

from .model import SystemDescriptionError


def not_plain_relative(path: str) -> bool:
    """An absolute path, one with a drive letter or with backslashes: none may name a file of the .ssp."""
    return path.startswith("/") or "\\" in path or path[1:2] == ":"


def inside(unzip_dir: Path, source: str, where: str) -> Path:
    """The file ``source`` names inside the unpacked .ssp; anything outside is refused."""
    if not source or not_plain_relative(source) or "://" in source:
        raise SystemDescriptionError(f"{where}: source {source!r} must be a relative path inside the .ssp")
    path = (unzip_dir / source).resolve()
    if not path.is_relative_to(unzip_dir.resolve()):
        raise SystemDescriptionError(f"{where}: source {source!r} points outside the .ssp")
    return path


def read_xml(unzip_dir: Path, source: str, where: str) -> ElementTree.Element:
    """The root element of the XML file ``source`` inside the unpacked .ssp."""
    try:
        return ElementTree.parse(inside(unzip_dir, source, where)).getroot()
    except (OSError, ElementTree.ParseError) as error:
        raise SystemDescriptionError(f"{where}: {source} cannot be read: {error}") from None


def check_archive(ssp_path: Path) -> None:
    """Refuse a zip that is not one, or whose member names could land outside its folder."""
    if not zipfile.is_zipfile(ssp_path):
        raise SystemDescriptionError(f"{ssp_path.name} is not an .ssp (not a zip archive)")
    with zipfile.ZipFile(ssp_path) as archive:
        for name in archive.namelist():
            if not_plain_relative(name) or ".." in name.split("/"):
                raise SystemDescriptionError(f"{ssp_path.name}: member {name!r} has an absolute or escaping path")
        if "SystemStructure.ssd" not in archive.namelist():
            raise SystemDescriptionError(f"{ssp_path.name} has no SystemStructure.ssd")
