"""The FMI variable types the master knows, and how each is exchanged: the SSP 1.0 connector
type it connects as, the suffix of its Get/Set functions, its C type and, for integers, its
range.

SSP 1.0 has five connector types for FMI's many: a Real connector carries FMI 2.0's Real and
FMI 3.0's Float64 and Float32; an Integer connector every integer type (a value is checked to
fit the receiving input's range); Boolean, String and Enumeration their own. FMI 3.0's
Enumeration is exchanged through the Int64 functions, FMI 2.0's through the Integer ones.
Binary and Clock variables are known only to be refused when a system wires them.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

# Integers up to this magnitude are exact in the master's signal vector of doubles.
EXACT_INTEGER = 1 << 53

# The connector types of SSP 1.0 (SystemStructureCommon.xsd), and what the master exchanges.
CONNECTOR_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
EXCHANGED_KINDS = ("Real", "Integer", "Boolean", "String", "Enumeration")
EXCHANGED = f"it exchanges {', '.join(EXCHANGED_KINDS[:-1])} and {EXCHANGED_KINDS[-1]} values"


@dataclass(frozen=True)
class FmiType:
    name: str           # as the model description names it: Float32, Int64, Enumeration, ...
    kind: str           # the SSP connector type it connects as; "Clock" for a clock
    call: str | None    # the Get/Set functions' suffix (fmi3GetInt64); None: not exchanged
    c_type: type | None
    low: int | None = None   # an integer type's range
    high: int | None = None

    @property
    def exchanged(self) -> bool:
        return self.call is not None

    @property
    def beyond_double(self) -> bool:
        """Whether a double cannot hold every value: a String, or an integer past 2^53."""
        return self.kind == "String" or (self.high is not None and self.high > EXACT_INTEGER)


def _integer(name: str, bits: int, signed: bool, kind: str = "Integer", call: str | None = None) -> FmiType:
    c_type = getattr(ctypes, f"c_{'' if signed else 'u'}int{bits}")
    low, high = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    return FmiType(name, kind, call or name, c_type, low, high)


FMI2_TYPES = {t.name: t for t in (
    FmiType("Real", "Real", "Real", ctypes.c_double),
    _integer("Integer", 32, True),
    FmiType("Boolean", "Boolean", "Boolean", ctypes.c_int),
    FmiType("String", "String", "String", ctypes.c_char_p),
    _integer("Enumeration", 32, True, "Enumeration", "Integer"),
)}

FMI3_TYPES = {t.name: t for t in (
    FmiType("Float64", "Real", "Float64", ctypes.c_double),
    FmiType("Float32", "Real", "Float32", ctypes.c_float),
    *(_integer(f"{'' if signed else 'U'}Int{bits}", bits, signed)
      for bits in (8, 16, 32, 64) for signed in (True, False)),
    FmiType("Boolean", "Boolean", "Boolean", ctypes.c_bool),
    FmiType("String", "String", "String", ctypes.c_char_p),
    _integer("Enumeration", 64, True, "Enumeration", "Int64"),
    FmiType("Binary", "Binary", None, None),
    FmiType("Clock", "Clock", None, None),
)}


def fmi_type(version: str, name: str) -> FmiType:
    """The type ``name`` of an FMI ``version`` ("2.0" or "3.0") model description."""
    return (FMI3_TYPES if version == "3.0" else FMI2_TYPES)[name]

