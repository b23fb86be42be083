"""phantom-cosim: co-simulation of the PHANToM haptic interface under Cartesian PID control.

The pure model code is in :mod:`phantom_cosim.model` (numpy only). This top-level module
imports nothing else, because it is bundled into every FMU.
"""

__version__ = "0.1.0"
