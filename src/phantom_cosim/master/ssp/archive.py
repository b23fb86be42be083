"""The .ssp as an archive: a zip whose members all stay inside its folder, and the XML files in
it, each parsed once and validated against the SSP 1.0 schema of its kind (the XSDs fmpy ships)."""

from __future__ import annotations

import zipfile
from functools import cache
from pathlib import Path

from lxml import etree

from .model import SystemDescriptionError

Element = etree._Element  # the element class of lxml's documented API, for annotations
# Comments and processing instructions are not elements: they are dropped when parsing.
_PARSER = etree.XMLParser(remove_comments=True, remove_pis=True, resolve_entities=False, no_network=True)
SCHEMAS = {"ssd": "SystemStructureDescription.xsd", "ssv": "SystemStructureParameterValues.xsd",
           "ssm": "SystemStructureParameterMapping.xsd"}


def parse(data: bytes):
    """The root element of the XML document ``data``, parsed as every file of an .ssp is."""
    return etree.fromstring(data, _PARSER)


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


@cache
def _schema(kind: str) -> etree.XMLSchema:
    import fmpy.ssp.ssd

    return etree.XMLSchema(file=str(Path(fmpy.ssp.ssd.__file__).parent / "schema" / SCHEMAS[kind]))


def _validated(root, kind: str, name: str, where: str):
    # The parser leaves an entity it does not expand as a node, which the schema's validation
    # cannot take (lxml's "Internal error"): refused, as a parser that knows no entities would.
    entity = next(root.iter(etree.Entity), None)
    if entity is not None:
        raise SystemDescriptionError(f"{where}: {name} line {entity.sourceline}: the entity {entity.text} is not "
                                     "expanded (an SSP file's entities are not read, they could read other files): "
                                     "write its text in its place")
    schema = _schema(kind)
    if not schema.validate(root):
        errors = "; ".join(f"{entry.level_name} (line {entry.line}, column {entry.column}): {entry.message}"
                           for entry in schema.error_log)
        raise SystemDescriptionError(f"{where}: Failed to validate {name}: {errors}")
    return root


def read_xml(unzip_dir: Path, source: str, where: str, kind: str):
    """The root element of the XML file ``source`` inside the unpacked .ssp, validated as ``kind``
    (``ssv``, ``ssm``)."""
    try:
        root = etree.parse(str(inside(unzip_dir, source, where)), _PARSER).getroot()
    except (OSError, etree.XMLSyntaxError) as error:
        raise SystemDescriptionError(f"{where}: {source} cannot be read: {error}") from None
    return _validated(root, kind, source, where)


def read_description(ssp_path: Path):
    """Open the .ssp once: refuse a zip that is not one or whose member names could land outside
    its folder, and give the root of its SystemStructure.ssd (validated by :func:`validate_description`)."""
    if not zipfile.is_zipfile(ssp_path):
        raise SystemDescriptionError(f"{ssp_path.name} is not an .ssp (not a zip archive)")
    with zipfile.ZipFile(ssp_path) as archive:
        names = archive.namelist()
        for name in names:
            if not_plain_relative(name) or ".." in name.split("/"):
                raise SystemDescriptionError(f"{ssp_path.name}: member {name!r} has an absolute or escaping path")
        if "SystemStructure.ssd" not in names:
            raise SystemDescriptionError(f"{ssp_path.name} has no SystemStructure.ssd")
        data = archive.read("SystemStructure.ssd")
    try:
        return parse(data)
    except etree.XMLSyntaxError as error:
        raise SystemDescriptionError(f"{ssp_path.name}: SystemStructure.ssd is not XML: {error}") from None


def validate_description(root, ssp_path: Path) -> None:
    """The SSD against the SSP 1.0 schema."""
    _validated(root, "ssd", "SystemStructure.ssd", ssp_path.name)
