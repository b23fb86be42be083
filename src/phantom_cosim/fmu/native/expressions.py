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


def _added(a: Expression | None, b: Expression | None) -> Expression | None:
    if a is None:
        return b
    return a if b is None else a + b


def _scaled(factor: Expression, tangent: Expression | None) -> Expression | None:
    if tangent is None:
        return None
    unit = tangent.operation == "constant" and float(tangent.text) == 1.0
    return factor if unit else factor * tangent


def tangents(expressions: list, seeds: dict[str, Expression]) -> list[Expression | None]:
    """Forward mode over the recorded operations: the tangent of each expression when each
    symbol named in ``seeds`` moves along its seed (an expression, typically a symbol ``dx[i]``)
    and every other symbol stays; None where the tangent is zero whatever the seeds.

    The tangents are expressions again, so :func:`c_statements` writes them beside the values,
    sharing the values' operations (``cos(q)`` computed once for the value and the tangent)."""
    memo: dict[int, Expression | None] = {}

    def tangent(node: Expression) -> Expression | None:
        if id(node) in memo:
            return memo[id(node)]
        operation, operands = node.operation, node.operands
        if operation == "symbol":
            result = seeds.get(node.text)
        elif operation == "constant":
            result = None
        else:
            da = tangent(operands[0])
            db = tangent(operands[1]) if len(operands) > 1 else None
            if operation == "+":
                result = _added(da, db)
            elif operation == "-":
                result = da if db is None else -db if da is None else da - db
            elif operation == "*":
                result = _added(_scaled(operands[1], da), _scaled(operands[0], db))
            elif operation == "/":  # (da - (a/b) db) / b, with a/b the node itself
                numerator = da if db is None else -(node * db) if da is None else da - node * db
                result = None if numerator is None else numerator / operands[1]
            elif operation == "neg":
                result = None if da is None else -da
            elif operation == "sin":
                result = _scaled(operands[0].cos(), da)
            elif operation == "cos":
                result = _scaled(-operands[0].sin(), da)
            elif operation == "sqrt":
                result = None if da is None else da / (2.0 * node)
            else:
                raise ValueError(f"no tangent rule for the operation {operation!r}")
        memo[id(node)] = result
        return result

    return [tangent(Expression.of(expression)) for expression in expressions]


def symbols_used(expression) -> set[str]:
    """The symbols an expression's value depends on (its structural dependencies)."""
    found: set[str] = set()
    seen: set[int] = set()
    stack = [Expression.of(expression)]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if node.operation == "symbol":
            found.add(node.text)
        stack.extend(node.operands)
    return found
