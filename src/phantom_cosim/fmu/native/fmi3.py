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

from . import model_exchange
from .variables import added_arrays, array_groups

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
    continuous = model_exchange.interface(slave.modelName)
    if continuous is not None:  # section 3.4: <ModelExchange> before <CoSimulation>
        ElementTree.SubElement(root, "ModelExchange", {
            "modelIdentifier": model_identifier, "needsCompletedIntegratorStep": "true",
            "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
            "providesDirectionalDerivatives": str(continuous.directional_derivatives).lower()})
    ElementTree.SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier, "canHandleVariableCommunicationStepSize": "true",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "hasEventMode": "false",
        "providesIntermediateUpdate": "false", "canReturnEarlyAfterIntermediateUpdate": "false"})
    for section in ("UnitDefinitions", "LogCategories", "DefaultExperiment"):
        element = fmi2.find(section)
        if element is not None:
            root.append(element)
    if continuous is not None:
        model_exchange.declare_units(root.find("UnitDefinitions"), continuous)
    for category in root.iter("Category"):
        category.set("description", category.get("description", "").replace("fmi2", "fmi3"))
    variables = ElementTree.SubElement(root, "ModelVariables")
    ElementTree.SubElement(variables, "Float64", {"name": "time", "valueReference": "0", "causality": "independent",
                                                  "variability": "continuous", "description": "simulation time"})
    outputs, inputs = [], []
    array_of: dict[str, int] = {}  # a scalar variable's name -> the value reference of its array
    groups = array_groups(slave)
    for vr, (name, members) in enumerate(groups, start=1):
        array_of.update({member.name: vr for member in members})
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
    elements = {int(e.get("valueReference")): e for e in variables}
    added = []
    for vr, (name, members) in enumerate(added_arrays(slave), start=len(groups) + 1):
        array_of.update({member.name: vr for member in members})
        element = ElementTree.SubElement(variables, "Float64", {
            "name": name, "valueReference": str(vr), "description": _base_description(members[0].description),
            "causality": "local", "variability": "continuous", "initial": "calculated", "unit": members[0].unit})
        ElementTree.SubElement(element, "Dimension", start=str(len(members)))
        elements[vr] = element
        added.append(vr)
    states = [] if continuous is None else continuous.states
    knowns = set(inputs) | {array_of[name] for name in states}

    def arrays(names) -> str:
        return " ".join(map(str, sorted({array_of[name] for name in names} & knowns)))

    derivatives: dict[int, set[str]] = {}  # a derivative array -> what its elements read, in state order
    for state, derivative, reads in zip(states, continuous.derivatives if states else [],
                                        continuous.derivative_dependencies if states else []):
        elements[array_of[derivative]].set("derivative", str(array_of[state]))
        derivatives.setdefault(array_of[derivative], set()).update(reads)
    structure = ElementTree.SubElement(root, "ModelStructure")
    for vr in outputs:
        members = [name for name, array in array_of.items() if array == vr]
        reads = [name for name, array in array_of.items() if array in inputs] if slave.direct_feedthrough else []
        if continuous is not None:
            reads += [name for member in members for name in continuous.output_dependencies.get(member, [])]
        ElementTree.SubElement(structure, "Output", valueReference=str(vr), dependencies=arrays(reads))
    for vr, reads in derivatives.items():
        ElementTree.SubElement(structure, "ContinuousStateDerivative", valueReference=str(vr),
                               dependencies=arrays(reads))
    for vr in sorted({*outputs, *derivatives, *added}):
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
