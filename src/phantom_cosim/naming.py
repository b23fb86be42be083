"""How the FMUs name vector and matrix elements: ``q[1]``..``q[3]``, ``waypoints[i,j]``.

FMI's structured naming convention with 1-based indices. Bundled into every FMU.
"""


def element_name(name: str, i: int, j: int | None = None) -> str:
    """``name[i]``, or ``name[i,j]`` for a matrix (1-based)."""
    return f"{name}[{i}]" if j is None else f"{name}[{i},{j}]"


def element_names(name: str, n: int = 3) -> list[str]:
    """``name[1]``..``name[n]``."""
    return [element_name(name, i) for i in range(1, n + 1)]


def array_element_names(name: str, shape: list[int]) -> list[str]:
    """The scalar names of a variable of ``shape``: itself ([]), ``name[i]`` or ``name[i,j]``
    (row-major)."""
    if not shape:
        return [name]
    if len(shape) == 1:
        return element_names(name, shape[0])
    return [element_name(name, i, j) for i in range(1, shape[0] + 1) for j in range(1, shape[1] + 1)]
