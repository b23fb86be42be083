"""Arithmetic traced into C: numbers that remember how they were computed.

The model's kernels are plain arithmetic on numbers (and numpy's on object arrays, whose
``np.sin(x)`` calls ``x.sin()``). Called with :class:`Expression` symbols instead of floats,
they build the graph of their computation, which :func:`c_statements` writes as C, one
operation per statement in the order Python evaluates them: the C computes what the Python
computes, operation for operation (the same IEEE-754 results where the C compiler contracts
nothing, hence ``-ffp-contract=off``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

_FUNCTIONS = {"sin", "cos", "sqrt"}


class Expression:
    """A value of the traced computation: a C symbol, a constant, or an operation on others."""

    __slots__ = ("operation", "operands", "text")

    def __init__(self, operation: str, operands: tuple = (), text: str = ""):
        self.operation = operation
        self.operands = operands
        self.text = text

    @staticmethod
    def of(value) -> Expression:
        if isinstance(value, Expression):
            return value
        if isinstance(value, (bool, np.bool_)):
            raise TypeError("a truth value cannot take part in traced arithmetic")
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"the constant {number!r} has no C literal")
        return Expression("constant", text=repr(number))

    def _binary(self, operation: str, other, reflected: bool = False):
        if isinstance(other, np.ndarray):
            return NotImplemented  # numpy applies the operation element by element
        operands = (Expression.of(other), self) if reflected else (self, Expression.of(other))
        return Expression(operation, operands)

    def __add__(self, other):
        return self._binary("+", other)

    def __radd__(self, other):
        return self._binary("+", other, True)

    def __sub__(self, other):
        return self._binary("-", other)

    def __rsub__(self, other):
        return self._binary("-", other, True)

    def __mul__(self, other):
        return self._binary("*", other)

    def __rmul__(self, other):
        return self._binary("*", other, True)

    def __truediv__(self, other):
        return self._binary("/", other)

    def __rtruediv__(self, other):
        return self._binary("/", other, True)

    def __neg__(self):
        return Expression("neg", (self,))

    def __pos__(self):
        return self

    def __bool__(self):
        raise TypeError("a traced value has no truth value: the kernel branches on data "
                        "(branches belong in the block's C, not in a traced kernel)")

    # numpy's functions on object arrays call these.
    def sin(self):
        return Expression("sin", (self,))

    def cos(self):
        return Expression("cos", (self,))

    def sqrt(self):
        return Expression("sqrt", (self,))


def symbol(text: str) -> Expression:
    """A value the C code already has under the name ``text`` (a parameter, ``k->A``, ``q[0]``)."""
    return Expression("symbol", text=text)


def symbols(texts: Iterable[str]) -> list[Expression]:
    return [symbol(text) for text in texts]


def c_statements(assignments: list[tuple[str, object]]) -> list[str]:
    """C statements computing every (target, expression) pair: each operation once (equal
    sub-expressions share a temporary), the targets assigned last, so a target may also be an
    input of the computation."""
    names: dict[tuple, str] = {}
    lines: list[str] = []

    def name_of(expression: Expression) -> str:
        if expression.operation in ("symbol", "constant"):
            return expression.text
        key = (expression.operation, *(name_of(operand) for operand in expression.operands))
        if key not in names:
            operation, *operands = key
            if operation in _FUNCTIONS:
                value = f"{operation}({operands[0]})"
            elif operation == "neg":
                value = f"-{operands[0]}"
            else:
                value = f"{operands[0]} {operation} {operands[1]}"
            names[key] = f"t{len(names)}"
            lines.append(f"const double {names[key]} = {value};")
        return names[key]

    results = [(target, name_of(Expression.of(expression))) for target, expression in assignments]
    return lines + [f"{target} = {value};" for target, value in results]
