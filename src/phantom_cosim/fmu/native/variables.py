"""A block's variables as C (``variables.h``, ``variables.c``), read from its Python FMU class:
the Python-free FMU has the same variables, value references, start values and ranges."""

from __future__ import annotations

import importlib.util
import math
import re
from pathlib import Path

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real

from . import model_exchange

HEADER_NAME = "variables.h"
SOURCE_NAME = "variables.c"
ARRAYS_NAME = "arrays.c"  # FMI 3.0 FMUs only
_KINDS = {Real: "KIND_REAL", Integer: "KIND_INTEGER", Boolean: "KIND_BOOLEAN"}
_CAUSALITIES = {Fmi2Causality.parameter: "CAUSALITY_PARAMETER", Fmi2Causality.input: "CAUSALITY_INPUT",
                Fmi2Causality.output: "CAUSALITY_OUTPUT"}


def block_slave(script: Path, class_name: str):
    """An instance of the Python FMU class ``class_name`` defined in ``script``."""
    spec = importlib.util.spec_from_file_location(f"phantom_cosim_native_{class_name}", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, class_name)(instance_name=class_name)


def _number(value: float) -> str:
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(float(value))


def _base(name: str) -> str:
    return re.sub(r"\[.*\]$", "", name)


def generate(slave, guid: str) -> dict[str, str]:
    """File name -> text of the block's two variable files; ``guid`` is the FMU's."""
    variables = list(slave.vars.values())
    if [v.value_reference for v in variables] != list(range(len(variables))):
        raise ValueError(f"{slave.modelName}: the value references are not 0..{len(variables) - 1} in order")
    rows, macros, slots, real_inputs = [], {}, {"KIND_REAL": 0, "KIND_INTEGER": 0}, []
    real_slot_of: dict[str, int] = {}
    for variable in variables:
        kind = next(code for cls, code in _KINDS.items() if isinstance(variable, cls))
        storage = "KIND_REAL" if kind == "KIND_REAL" else "KIND_INTEGER"
        slot = slots[storage]
        slots[storage] += 1
        if storage == "KIND_REAL":
            real_slot_of[variable.name] = slot
        macros.setdefault(("R_" if storage == "KIND_REAL" else "I_") + _base(variable.name), slot)
        if kind == "KIND_REAL" and variable.causality == Fmi2Causality.input:
            real_inputs.append(slot)
        declared = slave.declared[variable.value_reference]
        fixed = int(variable.causality == Fmi2Causality.parameter and variable.variability == Fmi2Variability.fixed)
        start = float(variable.getter())
        rows.append(f'    {{"{variable.name}", {kind}, {_CAUSALITIES[variable.causality]}, {fixed}, {slot}, '
                    f"{_number(declared.minimum)}, {_number(declared.maximum)}, {_number(start)}}},")
    continuous = model_exchange.interface(slave.modelName)
    for added in continuous.added if continuous else []:
        real_slot_of[added.name] = slots["KIND_REAL"]
        macros.setdefault(f"R_{added.c_name}", slots["KIND_REAL"])
        rows.append(f'    {{"{added.name}", KIND_REAL, CAUSALITY_LOCAL, 0, {slots["KIND_REAL"]}, -INFINITY, INFINITY, '
                    '0.0},')
        slots["KIND_REAL"] += 1
    state_slots = [real_slot_of[name] for name in continuous.states] if continuous else []
    derivative_slots = [real_slot_of[name] for name in continuous.derivatives] if continuous else []
    comment = f"/* Written by phantom-cosim's build from the Python FMU {slave.modelName}: do not edit. */"
    header = "\n".join([comment, "#ifndef PHANTOM_VARIABLES_H", "#define PHANTOM_VARIABLES_H", "",
                        "/* The first slot of each variable (a vector's first element) in Instance.reals (R_) or",
                        " * Instance.integers (I_). */",
                        *(f"#define {name} {slot}" for name, slot in macros.items()), "",
                        "/* The continuous states a host integrates (model exchange). */",
                        f"#define BLOCK_STATE_COUNT {len(state_slots)}", "", "#endif", ""])
    hooks = (["extern const ContinuousHooks continuous_hooks; /* the block file's */",
              "const ContinuousHooks *const block_hooks = &continuous_hooks;"] if continuous
             else ["const ContinuousHooks *const block_hooks = NULL; /* stepped only */"])
    source = "\n".join([
        comment, "#include <math.h>", "", '#include "native.h"', "",
        f'const char block_model[] = "{slave.modelName}";', f'const char fmu_guid[] = "{guid}";',
        f"const int block_direct_feedthrough = {int(slave.direct_feedthrough)};",
        f"const size_t block_variable_count = {len(rows)}, block_real_count = {slots['KIND_REAL']}, "
        f"block_integer_count = {slots['KIND_INTEGER']};", "",
        "const Variable block_variables[] = {", *rows, "};",
        f"const int block_real_input_slots[] = {{{', '.join(map(str, [*real_inputs, -1]))}}};", "",
        *hooks, f"const int block_state_slots[] = {{{', '.join(map(str, [*state_slots, -1]))}}};",
        f"const int block_derivative_slots[] = {{{', '.join(map(str, [*derivative_slots, -1]))}}};", ""])
    return {HEADER_NAME: header, SOURCE_NAME: source}


def array_groups(slave) -> list[tuple[str, list]]:
    """The variables as FMI 3.0 declares them: (name, its scalar variables) in value-reference
    order, a vector's or a matrix's elements (``q[1]``..``q[3]``, ``waypoints[i,j]``) in one."""
    groups: list[tuple[str, list]] = []
    for variable in slave.vars.values():
        base = _base(variable.name)
        if groups and groups[-1][0] == base and base != variable.name:
            groups[-1][1].append(variable)
        else:
            if any(name == base for name, _ in groups):
                raise ValueError(f"{slave.modelName}: the elements of {base} are not consecutive")
            groups.append((base, [variable]))
    return groups


def added_arrays(slave) -> list[tuple[str, list]]:
    """The FMI 3.0 arrays of the variables Model Exchange adds (after the Python FMU's, from its
    last value reference on): (name, its Locals)."""
    continuous = model_exchange.interface(slave.modelName)
    groups: dict[str, list] = {}
    for added in continuous.added if continuous else []:
        groups.setdefault(added.array, []).append(added)
    return list(groups.items())


def generate_arrays(slave) -> dict[str, str]:
    """``arrays.c``: the FMI 3.0 variables over the scalar ones (value reference = index + 1)."""
    rows, scalars = [], 0
    for name, members in array_groups(slave):
        kind = next(code for cls, code in _KINDS.items() if isinstance(members[0], cls))
        rows.append(f'    {{"{name}", {kind}, {members[0].value_reference}, {len(members)}}},')
        scalars = max(scalars, members[0].value_reference + len(members))
    first = len(slave.vars)
    for name, members in added_arrays(slave):
        rows.append(f'    {{"{name}", KIND_REAL, {first}, {len(members)}}},')
        first += len(members)
        scalars = max(scalars, first)
    comment = f"/* Written by phantom-cosim's build from the Python FMU {slave.modelName}: do not edit. */"
    references = ", ".join(map(str, range(scalars)))
    return {ARRAYS_NAME: "\n".join([comment, '#include "block_arrays.h"', "", "const ArrayVariable block_arrays[] = {",
                                     *rows, "};", f"const size_t block_array_count = {len(rows)};",
                                     f"const unsigned block_scalar_references[] = {{{references}}};", ""])}
