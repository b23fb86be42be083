"""The FMU runtime: the slave base class every FMU of the project bundles.

Generic FMI 2.0 co-simulation support on top of pythonfmu (numpy and the standard library
only; nothing of the PHANToM): variables with units and ranges, the model description,
value access under FMI 2.0's rules, and the complete FMU state. The build copies this
package into each FMU under a name stamped with the bundled code's digest, so any number of
FMU builds and the installed project coexist in one interpreter; every import inside it is
relative for that reason.
"""

from .slave import INPUT, OUTPUT, PARAMETER, BlockSlave, Refusal

__all__ = ["BlockSlave", "INPUT", "OUTPUT", "PARAMETER", "Refusal"]
