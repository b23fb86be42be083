"""Building the FMUs: ``build`` (the three blocks and the .ssp), ``bundle`` (the code each FMU
carries, under a package name of its own build), ``binary`` and ``fmi2/`` (the FMUs' own FMI 2.0
binary and its C sources), ``docs`` (each FMU's documentation/), ``native`` (the Python-free
FMUs, FMI 2.0 and FMI 3.0, from C generated from the model)."""
