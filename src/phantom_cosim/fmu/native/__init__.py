"""The Python-free FMUs: the same three blocks in plain C, beside the pythonfmu FMUs.

``equations`` writes the model's arithmetic as C by tracing the Python model with symbols
(``expressions``); ``variables`` writes each block's variable table from its Python FMU class;
``c/`` holds the FMI 2.0 layer shared by the blocks and each block's control flow; ``build``
packs them with their ``sources/`` and binaries into FMUs.
"""
