"""How the FMUs name vector and matrix elements: ``q[1]``..``q[3]``, ``waypoints[i,j]``.

FMI's structured naming convention with 1-based indices. Bundled into every FMU.
"""


def element_name(name: str, i: int, j: int | None = None) -> str:
    """``name[i]``, or ``name[i,j]`` for a matrix (1-based)."""
    return f"{name}[{i}]" if j is None else f"{name}[{i},{j}]"


def element_names(name: str, n: int = 3) -> list[str]:
    """``name[1]``..``name[n]``."""
    return [element_name(name, i) for i in range(1, n + 1)]
