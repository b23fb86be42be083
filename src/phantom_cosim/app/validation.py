"""fmpy's validation of an FMU, with its check of structured variable names made fast.

fmpy parses each structured name with an Earley parser (lark), about 0.7 ms a name: some 140 s
for an FMU of 200 000 variables. The grammar (FMI 2.0, section 2.2.9 "Variable Naming
Conventions") is regular, so one regular expression decides the names in microseconds (the
same as fmpy's parser, but in a quoted name an escape is a backslash and one of ' " ? \\ a b f n
r t v, as the standard has it, where fmpy's reading also takes a lone backslash, a tab or a line
feed); the rest of fmpy's validation runs as fmpy has it.
"""

from __future__ import annotations

import re
from pathlib import Path

_DIGITS = "[0-9]+"
_BNAME = (r"(?:[_a-zA-Z][_a-zA-Z0-9]*"  # nondigit (nondigit | digit)*
          r"|'(?:[_a-zA-Z0-9!#$%&()*+,\-./:;<>=?@\[\]^{}|~ ]|\\['\"?\\abfnrtv])+')")  # qname
_INDICES = rf"(?:\[{_DIGITS}(?:,{_DIGITS})*\])"
_IDENTIFIER = rf"{_BNAME}{_INDICES}?(?:\.{_BNAME}{_INDICES}?)*"
STRUCTURED_NAME = re.compile(rf"{_IDENTIFIER}|der\({_IDENTIFIER}(?:,{_DIGITS})?\)")


def structured_name_problems(description) -> list[str]:
    """fmpy's problem text for each name that breaks the structured naming convention."""
    return [f'"{v.name}" (line {v.sourceline}) is not a legal variable name for naming convention "structured".'
            for v in description.modelVariables if STRUCTURED_NAME.fullmatch(v.name) is None]


def validation_problems(fmu_path: Path) -> list[str]:
    """What fmpy's validate_fmu finds (the archive's paths, the schema, unique and legal names,
    the ModelStructure, start values, causality and variability, units), with structured names
    checked by STRUCTURED_NAME."""
    import zipfile

    from fmpy import read_model_description
    from fmpy.model_description import ValidationError
    from fmpy.validation import _validate_variable_names

    with zipfile.ZipFile(fmu_path) as archive:
        problems = [f'The file path "{item.orig_filename}" contains a backslash.'
                    for item in archive.filelist if "\\" in item.orig_filename]
    try:
        description = read_model_description(str(fmu_path), validate=True, validate_model_structure=True)
    except ValidationError as error:
        return problems + list(error.problems)
    except Exception as error:  # fmpy raises lxml, zipfile and plain exceptions
        return problems + [str(error)]
    if description.variableNamingConvention == "structured":
        return problems + structured_name_problems(description)
    return problems + _validate_variable_names(description)  # flat: fmpy's own, a scan of characters
