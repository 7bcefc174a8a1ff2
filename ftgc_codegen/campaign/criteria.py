"""Success criteria: a small, safe expression language over a run's metrics.

Grammar (a subset of Python's expression syntax, interpreted here node by node, never passed to eval):
  names (metrics), numbers, strings, True/False (also true/false), and/or/not, comparisons (chained too),
  + - * / %, unary -, and the calls abs(x), min(a, b, ...), max(a, b, ...), isfinite(x), isnan(x).
Anything else (attributes, subscripts, lambdas, comprehensions, ** , keyword arguments, other calls) is refused
when the expression is parsed, so a campaign file cannot run code. Size is bounded where the file is loaded: at most
_MAX_LEN characters, _MAX_DEPTH levels of nesting and _MAX_NODES terms; arithmetic takes numbers only (text can be
compared, never repeated or formatted), so no criterion can exhaust memory or the stack.
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Mapping
from typing import Any

from ..errors import FtgcError


class CriteriaError(FtgcError):
    """A success expression is malformed, uses a construct that is not allowed, or names an unknown metric."""


def _isfinite(x: Any) -> bool:
    return math.isfinite(float(x))


def _isnan(x: Any) -> bool:
    return math.isnan(float(x))


FUNCTIONS: dict[str, Callable[..., Any]] = {"abs": abs, "min": min, "max": max, "isfinite": _isfinite,
                                            "isnan": _isnan}
CONSTANTS = {"True": True, "False": False, "true": True, "false": False}
_BINOPS: dict[type, Callable[[Any, Any], Any]] = {ast.Add: operator.add, ast.Sub: operator.sub,
                                                  ast.Mult: operator.mul, ast.Div: operator.truediv,
                                                  ast.Mod: operator.mod}
_CMPOPS: dict[type, Callable[[Any, Any], bool]] = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
                                                   ast.GtE: operator.ge, ast.Eq: operator.eq, ast.NotEq: operator.ne}
_MAX_LEN = 2000  # a criterion is a line or two; this bounds parse time
_MAX_DEPTH = 40  # nesting levels of the expression tree (the evaluator recurses once per level)
_MAX_NODES = 500  # terms of the expression tree


def _bounded(text: str) -> ast.AST:
    """Parse with the nesting checked first on the text (the parser itself recurses per unary sign or bracket)."""
    depth = run = 0
    for ch in text:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        run = run + 1 if ch in "-+~" else (run if ch.isspace() else 0)
        if depth > _MAX_DEPTH or run > _MAX_DEPTH:
            raise CriteriaError(f"success criteria nested deeper than {_MAX_DEPTH} levels")
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise CriteriaError(f"success criteria {text!r}: syntax error at column {exc.offset}") from None
    except (RecursionError, MemoryError):
        raise CriteriaError(f"success criteria nested deeper than {_MAX_DEPTH} levels") from None
    nodes = 0
    todo = [(tree.body, 1)]
    while todo:  # iterative: the depth is measured without recursing into it
        node, d = todo.pop()
        nodes += 1
        if d > _MAX_DEPTH:
            raise CriteriaError(f"success criteria nested deeper than {_MAX_DEPTH} levels")
        if nodes > _MAX_NODES:
            raise CriteriaError(f"success criteria has more than {_MAX_NODES} terms")
        todo.extend((c, d + 1) for c in ast.iter_child_nodes(node))
    return tree


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float))  # bool is an int: True + 1 is allowed, 'ab' * 3 is not


class Criteria:
    """A parsed success expression; ``evaluate(metrics)`` gives True or False."""

    def __init__(self, text: str) -> None:
        if not isinstance(text, str) or not text.strip():
            raise CriteriaError("success criteria must be a non-empty expression string")
        if len(text) > _MAX_LEN:
            raise CriteriaError(f"success criteria longer than {_MAX_LEN} characters")
        self.text = " ".join(text.split())
        tree = _bounded(self.text)
        self.names: set[str] = set()
        self._check(tree.body)
        self._tree = tree.body

    def _check(self, node: ast.AST) -> None:
        if isinstance(node, ast.BoolOp) and isinstance(node.op, (ast.And, ast.Or)):
            for v in node.values:
                self._check(v)
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.Not, ast.USub, ast.UAdd)):
            self._check(node.operand)
        elif isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            for side in (node.left, node.right):
                if isinstance(side, ast.Constant) and isinstance(side.value, str):
                    raise CriteriaError(f"success criteria {self.text!r}: arithmetic on text "
                                        f"({ast.unparse(node)!r}) not allowed; text can only be compared")
            self._check(node.left)
            self._check(node.right)
        elif isinstance(node, ast.Compare) and all(type(o) in _CMPOPS for o in node.ops):
            self._check(node.left)
            for c in node.comparators:
                self._check(c)
        elif isinstance(node, ast.Call):
            if not (isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS) or node.keywords:
                what = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
                raise CriteriaError(f"success criteria {self.text!r}: call of {what!r} not allowed; "
                                    f"functions: {', '.join(FUNCTIONS)}")
            if not node.args:
                raise CriteriaError(f"success criteria {self.text!r}: {node.func.id}() needs an argument")
            for a in node.args:
                if isinstance(a, ast.Starred):
                    raise CriteriaError(f"success criteria {self.text!r}: *arguments are not allowed")
                self._check(a)
        elif isinstance(node, ast.Name):
            if node.id.startswith("_"):
                raise CriteriaError(f"success criteria {self.text!r}: name {node.id!r} not allowed")
            if node.id not in CONSTANTS:
                self.names.add(node.id)
        elif isinstance(node, ast.Constant) and type(node.value) in (int, float, bool, str):
            pass
        else:
            raise CriteriaError(f"success criteria {self.text!r}: {type(node).__name__} "
                                f"({ast.unparse(node)!r}) not allowed; use metrics, numbers, comparisons, "
                                f"and/or/not, + - * / % and {', '.join(FUNCTIONS)}()")

    def evaluate(self, metrics: Mapping[str, Any]) -> bool:
        missing = sorted(n for n in self.names if n not in metrics)
        if missing:
            raise CriteriaError(f"success criteria name unknown metric(s) {', '.join(missing)}; "
                                f"metrics: {', '.join(sorted(metrics))}")
        try:
            return bool(self._eval(self._tree, metrics))
        except (TypeError, ValueError, ZeroDivisionError, OverflowError, MemoryError, RecursionError) as exc:
            raise CriteriaError(f"success criteria {self.text!r}: {type(exc).__name__}: {exc}") from None

    def _eval(self, node: ast.AST, m: Mapping[str, Any]) -> Any:
        if isinstance(node, ast.BoolOp):
            if isinstance(node.op, ast.And):
                return all(self._eval(v, m) for v in node.values)
            return any(self._eval(v, m) for v in node.values)
        if isinstance(node, ast.UnaryOp):
            v = self._eval(node.operand, m)
            return (not v) if isinstance(node.op, ast.Not) else (-v if isinstance(node.op, ast.USub) else +v)
        if isinstance(node, ast.BinOp):
            a, b = self._eval(node.left, m), self._eval(node.right, m)
            if not (_is_number(a) and _is_number(b)):
                raise TypeError(f"arithmetic needs numbers, got {type(a).__name__} and {type(b).__name__} "
                                f"in {ast.unparse(node)!r}")
            return _BINOPS[type(node.op)](a, b)
        if isinstance(node, ast.Compare):
            left = self._eval(node.left, m)
            for op, c in zip(node.ops, node.comparators):
                right = self._eval(c, m)
                if not _CMPOPS[type(op)](left, right):
                    return False
                left = right
            return True
        if isinstance(node, ast.Call):
            return FUNCTIONS[node.func.id](*(self._eval(a, m) for a in node.args))
        if isinstance(node, ast.Name):
            return CONSTANTS[node.id] if node.id in CONSTANTS else m[node.id]
        if isinstance(node, ast.Constant):
            return node.value
        raise CriteriaError(f"success criteria: unexpected {type(node).__name__}")  # _check refused it already

    def thresholds(self) -> dict[str, list[float]]:
        """Numbers a metric is compared against directly (``m < 3``, ``abs(m) < 10``), for reference lines."""
        out: dict[str, list[float]] = {}
        for node in ast.walk(self._tree):
            if not isinstance(node, ast.Compare):
                continue
            terms = [node.left, *node.comparators]
            for a, b in zip(terms, terms[1:]):
                for x, y in ((a, b), (b, a)):
                    if isinstance(x, ast.Call) and x.func.id == "abs" and len(x.args) == 1:
                        x = x.args[0]
                    if isinstance(x, ast.Name) and isinstance(y, ast.Constant) and isinstance(y.value, (int, float)) \
                            and not isinstance(y.value, bool):
                        out.setdefault(x.id, []).append(float(y.value))
        return out

    def __repr__(self) -> str:
        return f"Criteria({self.text!r})"
