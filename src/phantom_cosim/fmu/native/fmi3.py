"""The FMI 3.0 face of the Python-free FMUs: ``modelDescription.xml`` with array variables and
``sources/buildDescription.xml``, both from the FMI 2.0 FMU's description and its Python class.

A vector ``q[1]``..``q[3]`` becomes one Float64 ``q`` with a Dimension of 3, the waypoint table
one 16 x 3 Float64; Integer becomes Int32; value reference 0 is the independent variable time,
then the variables in FMI 2.0 order from 1. Units, ranges, starts, causality and variability are
the FMI 2.0 ones.
"""

from __future__ import annotations

import re
from xml.etree import ElementTree

from .variables import array_groups

# FMI 2.0 platform -> FMI 3.0 platform tuples, one binary each (darwin64's two architectures apart).
PLATFORM_TUPLES = {"linux64": ("x86_64-linux",), "win64": ("x86_64-windows",),
                   "darwin64": ("x86_64-darwin", "aarch64-darwin")}
TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
GENERATION_TOOL = "phantom-cosim (Python-free C, FMI 3.0, generated from the Python model)"


def _base_description(text: str) -> str:
    return re.sub(r", (element \d+|row \d+, column \d+)$", "", text or "")


def model_description(fmi2_xml: bytes, slave, token: str, model_identifier: str) -> bytes:
    """The FMI 3.0 model description of the block whose FMI 2.0 one is ``fmi2_xml``."""
    fmi2 = ElementTree.fromstring(fmi2_xml)
    scalars = {int(e.get("valueReference")): e for e in fmi2.find("ModelVariables")}
    root = ElementTree.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": fmi2.get("modelName"), "instantiationToken": token,
        "description": fmi2.get("description", ""), "author": fmi2.get("author", ""),
        "generationTool": GENERATION_TOOL, "variableNamingConvention": "structured"})
    if fmi2.get("generationDateAndTime"):  # the build's date, when it records one (SOURCE_DATE_EPOCH)
        root.set("generationDateAndTime", fmi2.get("generationDateAndTime"))
    ElementTree.SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier, "canHandleVariableCommunicationStepSize": "true",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "hasEventMode": "false",
        "providesIntermediateUpdate": "false", "canReturnEarlyAfterIntermediateUpdate": "false"})
    for section in ("UnitDefinitions", "LogCategories", "DefaultExperiment"):
        element = fmi2.find(section)
        if element is not None:
            root.append(element)
    for category in root.iter("Category"):
        category.set("description", category.get("description", "").replace("fmi2", "fmi3"))
    variables = ElementTree.SubElement(root, "ModelVariables")
    ElementTree.SubElement(variables, "Float64", {"name": "time", "valueReference": "0", "causality": "independent",
                                                  "variability": "continuous", "description": "simulation time"})
    outputs, inputs = [], []
    for vr, (name, members) in enumerate(array_groups(slave), start=1):
        first = scalars[members[0].value_reference]
        typed = first[0]
        attributes = {"name": name, "valueReference": str(vr),
                      "description": _base_description(first.get("description")),
                      "causality": first.get("causality"), "variability": first.get("variability")}
        if first.get("initial"):
            attributes["initial"] = first.get("initial")
        attributes.update({k: v for k, v in typed.attrib.items() if k in ("unit", "min", "max")})
        starts = [scalars[m.value_reference][0].get("start") for m in members]
        if starts[0] is not None:
            attributes["start"] = " ".join(starts)
        element = ElementTree.SubElement(variables, TYPES[typed.tag], attributes)
        if name != members[0].name:  # an array: its shape from its last element's indices
            last = re.search(r"\[(\d+)(?:,(\d+))?\]$", members[-1].name)
            for size in filter(None, last.groups()):
                ElementTree.SubElement(element, "Dimension", start=size)
        {"output": outputs, "input": inputs}.get(attributes["causality"], []).append(vr)
    structure = ElementTree.SubElement(root, "ModelStructure")
    dependencies = " ".join(map(str, inputs)) if slave.direct_feedthrough else ""
    for vr in outputs:
        ElementTree.SubElement(structure, "Output", valueReference=str(vr), dependencies=dependencies)
    for vr in outputs:
        ElementTree.SubElement(structure, "InitialUnknown", valueReference=str(vr))
    ElementTree.indent(root, "\t")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root, encoding="utf-8")


def build_description(model_identifier: str, sources: list[str], compiler_flags: tuple[str, ...]) -> bytes:
    """``sources/buildDescription.xml``: what fmpy's build_platform_binary (or any FMI 3.0 tool)
    compiles, and the flags the shipped binaries were compiled with that the result depends on."""
    root = ElementTree.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = ElementTree.SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier)
    files = ElementTree.SubElement(configuration, "SourceFileSet", language="C11",
                                   compilerOptions=" ".join(compiler_flags))
    for name in sources:
        ElementTree.SubElement(files, "SourceFile", name=name)
    ElementTree.indent(root, "\t")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root, encoding="utf-8")
