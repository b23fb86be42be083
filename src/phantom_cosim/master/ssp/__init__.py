"""The SSP 1.0 reader of the master: an .ssp archive into a checked System."""

from .model import Component, Connection, ReplacementError, System, SystemDescriptionError, Variable
from .reader import load_system, write_with_replacements

__all__ = ["Component", "Connection", "ReplacementError", "System", "SystemDescriptionError", "Variable",
           "load_system", "write_with_replacements"]
