"""Formulas of time written in a scenario, parsed (never ``eval``'d) into numpy functions.

A formula such as ``"8*t - 2*sin(2*pi*t)"`` is parsed with :mod:`ast` and accepted only
if every node is on a short whitelist: numbers, the variable ``t`` (seconds), the
constants ``pi`` and ``e``, the operators ``+ - * / **`` and unary ``-``/``+``, and calls
of the functions in :data:`FUNCTIONS` with positional arguments.  The tree is then turned
into nested numpy closures, so nothing of the text is ever executed: no names, attributes,
subscripts, comprehensions, lambdas or keyword arguments can reach Python.  Its size is
bounded (:data:`MAX_CHARACTERS`, :data:`MAX_NODES`); numbers are floats (a literal beyond
the float range is refused), so ``9**9**9`` overflows to ``inf`` (refused where the values
are checked) instead of building a huge integer.
"""

from __future__ import annotations

import ast
from collections.abc import Callable

import numpy as np

__all__ = ["FUNCTIONS", "MAX_CHARACTERS", "MAX_NODES", "compile_expression"]

#: the functions a formula may call, each applied element-wise to numpy arrays
FUNCTIONS: dict[str, Callable[..., np.ndarray]] = {
    "sin": np.sin, "cos": np.cos, "tan": np.tan, "exp": np.exp, "log": np.log,
    "sqrt": np.sqrt, "tanh": np.tanh, "abs": np.abs, "sign": np.sign,
    "minimum": np.minimum, "maximum": np.maximum,
}
#: how many arguments each function takes (a ufunc's extra positional one is ``out``)
_ARITY = {name: 2 if name in ("minimum", "maximum") else 1 for name in FUNCTIONS}
_CONSTANTS = {"pi": np.pi, "e": np.e}
_LARGEST = float(np.finfo(float).max)
_BINARY = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply,
           ast.Div: np.divide, ast.Pow: np.power}
_UNARY = {ast.USub: np.negative, ast.UAdd: np.positive}
#: longest formula accepted, in characters
MAX_CHARACTERS = 500
#: most syntax-tree nodes a formula may have
MAX_NODES = 200
_ALLOWED = ("numbers, t, pi, e, + - * / **, unary -, and calls of "
            + " ".join(sorted(FUNCTIONS)))


def compile_expression(text: str, *, where: str = "expression") -> Callable[[np.ndarray], np.ndarray]:
    """The numpy function ``t -> value`` a formula describes (``t`` an array of seconds).

    Parameters
    ----------
    text : str
        The formula, e.g. ``"8*t - 2*sin(2*pi*t)"``.
    where : str
        Names the formula in errors (a scenario passes its key path).

    Raises
    ------
    ValueError
        One line naming ``where`` and the offending token: a syntax error, a name other
        than ``t``/``pi``/``e``, an unknown function, a construct not on the whitelist,
        or a formula over the size bounds.

    Examples
    --------
    >>> import numpy as np
    >>> from qcontrol.expressions import compile_expression
    >>> f = compile_expression("8*t - 2*sin(2*pi*t)")
    >>> [round(v, 6) for v in f(np.array([0.0, 0.25, 0.5])).tolist()]
    [0.0, 0.0, 4.0]
    >>> compile_expression("t.__class__", where="task.profile.expression")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: task.profile.expression: 't.__class__' is not allowed (allowed: numbers, t, pi, ...)
    """
    if not isinstance(text, str):
        raise ValueError(f"{where}: must be a formula in t as a string, got {text!r:.60}")
    if len(text) > MAX_CHARACTERS:
        raise ValueError(f"{where}: the formula has {len(text)} characters, over the limit of "
                         f"{MAX_CHARACTERS}")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as error:
        raise ValueError(f"{where}: invalid formula {text.strip()!r:.60} (syntax error at "
                         f"column {error.offset})") from None
    count = sum(1 for _ in ast.walk(tree))
    if count > MAX_NODES:
        raise ValueError(f"{where}: the formula has {count} syntax nodes, over the limit of "
                         f"{MAX_NODES}")
    root = _build(tree.body, text, where)

    def formula(t: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):  # overflow / log(0) give inf, nan: the caller checks
            return root(np.asarray(t, dtype=float))

    return formula


def _refuse(node: ast.AST, text: str, where: str) -> ValueError:
    token = ast.get_source_segment(text.strip(), node) or type(node).__name__
    if isinstance(node, ast.Call):  # the called thing: a name, or what builds it
        return _refuse(node.func, text, where) if not isinstance(node.func, ast.Name) else \
            ValueError(f"{where}: {node.func.id!r} is not allowed (allowed: {_ALLOWED})")
    return ValueError(f"{where}: {token!r} is not allowed (allowed: {_ALLOWED})")


def _build(node: ast.AST, text: str, where: str) -> Callable[[np.ndarray], np.ndarray]:
    """A closure ``t -> values`` for one whitelisted node (anything else is refused)."""
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        value = float(node.value) if abs(node.value) <= _LARGEST else np.inf
        if not np.isfinite(value):  # 1e999 is inf; int(10**400) does not convert
            token = ast.get_source_segment(text.strip(), node) or repr(node.value)
            shown = token if len(token) <= 20 else token[:17] + "..."
            raise ValueError(f"{where}: the number {shown!r} is beyond the float range "
                             f"(about ±{_LARGEST:.2g})")
        return lambda t: np.full(np.shape(t), value)
    if isinstance(node, ast.Name):
        if node.id == "t":
            return lambda t: np.asarray(t, dtype=float)
        if node.id in _CONSTANTS:
            value = _CONSTANTS[node.id]
            return lambda t: np.full(np.shape(t), value)
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        op = _BINARY[type(node.op)]
        left, right = _build(node.left, text, where), _build(node.right, text, where)
        return lambda t: op(left(t), right(t))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        op, operand = _UNARY[type(node.op)], _build(node.operand, text, where)
        return lambda t: op(operand(t))
    if isinstance(node, ast.Call) and node.keywords:
        raise ValueError(f"{where}: keyword argument {node.keywords[0].arg!r} is not allowed "
                         f"(allowed: {_ALLOWED})")
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS:
        function = FUNCTIONS[node.func.id]
        if len(node.args) != _ARITY[node.func.id]:
            raise ValueError(f"{where}: {node.func.id}() takes {_ARITY[node.func.id]} "
                             f"argument(s), got {len(node.args)}")
        args = [_build(arg, text, where) for arg in node.args]
        return lambda t: function(*(arg(t) for arg in args))
    raise _refuse(node, text, where)
