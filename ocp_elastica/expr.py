"""Safe evaluation of the arithmetic expressions allowed in problem files (e.g. ``length = "6*pi"``)."""

from __future__ import annotations

import ast
import math
import operator

_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_NAMES = {"pi": math.pi}
MAX_LENGTH = 200  # characters: problem-file arithmetic is short; this bounds parsing time and memory


def evaluate(text: str) -> float:
    """Evaluate a string made of numbers, ``pi``, ``+ - * / **`` and parentheses.

    Raises ``ValueError`` naming what is not allowed (no names, calls or attributes are evaluated); the
    arithmetic is done in floating point, so it cannot run away (``9**9**9`` overflows at once).
    """
    if len(text) > MAX_LENGTH:
        raise ValueError(f"expression longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, RecursionError, MemoryError, ValueError) as exc:
        raise ValueError(f"cannot parse {text!r} as arithmetic ({getattr(exc, 'msg', type(exc).__name__)})") from None
    try:
        value = _eval(tree.body)
    except ZeroDivisionError:
        raise ValueError(f"{text!r} divides by zero") from None
    except (OverflowError, RecursionError):
        raise ValueError(f"{text!r} is too large to evaluate") from None
    if isinstance(value, complex):
        raise ValueError(f"{text!r} is not a real number")
    return float(value)


def _eval(node: ast.AST) -> float:
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id in _NAMES:
        return _NAMES[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return _BINARY[type(node.op)](_eval(node.left), _eval(node.right))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_eval(node.operand))
    raise ValueError(f"'{ast.unparse(node)}' is not allowed (only numbers, pi, + - * / ** and parentheses)")
