"""A whitelist parser from expression text to SymPy: nothing in a model file is ever evaluated.

The text is parsed by :func:`ast.parse` (which builds a syntax tree and runs nothing) and the tree is
walked node by node; only numbers, known names, ``+ - * / **``, one comparison and the functions in
:data:`FUNCTIONS` are accepted.
"""

import ast
import math

import sympy as sp

__all__ = ["FUNCTIONS", "ExprSyntaxError", "parse_expr", "parse_inequality"]

MAX_LENGTH = 4000
MAX_DEPTH = 40
MAX_NODES = 2000
MAX_EXPONENT = 64

FUNCTIONS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan,
    "asin": sp.asin, "acos": sp.acos, "atan": sp.atan, "atan2": sp.atan2,
    "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh,
    "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt, "abs": sp.Abs,
    "min": sp.Min, "max": sp.Max,
}
ARITY = {"atan2": (2, 2), "min": (2, 8), "max": (2, 8)}
CONSTANTS = {"pi": sp.pi}

_BINOPS = {ast.Add: sp.Add, ast.Sub: None, ast.Mult: sp.Mul, ast.Div: None, ast.Pow: None}
_COMPARE = (ast.Lt, ast.LtE, ast.Gt, ast.GtE)


class ExprSyntaxError(ValueError):
    """An expression uses something outside the whitelist; the message says what."""


def _number(value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ExprSyntaxError(f"unsupported literal {value!r}")
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ExprSyntaxError("numbers must be finite")
        # The decimal the user wrote, exactly (0.7 -> 7/10), so solving stays exact.
        return sp.Rational(repr(value))
    if abs(value) > 2**63:
        raise ExprSyntaxError("integer literal too large")
    return sp.Integer(value)


def _power(base, exponent):
    if exponent.is_Number:
        if abs(exponent) > MAX_EXPONENT:
            raise ExprSyntaxError(f"exponent {exponent} is larger than {MAX_EXPONENT}")
        if base.is_Number and base != 0:
            magnitude = float(exponent) * math.log10(abs(float(base)))
            if magnitude > 300:
                raise ExprSyntaxError("power is too large for a double")
    return sp.Pow(base, exponent)


class _Builder:
    def __init__(self, names):
        self.names = names
        self.count = 0

    def build(self, node):
        self.count += 1
        if self.count > MAX_NODES:
            raise ExprSyntaxError(f"expression has more than {MAX_NODES} terms")
        if isinstance(node, ast.Constant):
            return _number(node.value)
        if isinstance(node, ast.Name):
            if node.id in self.names:
                return self.names[node.id]
            if node.id in CONSTANTS:
                return CONSTANTS[node.id]
            known = ", ".join(sorted(self.names)) or "none"
            raise ExprSyntaxError(f"unknown name {node.id!r} (known: {known})")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            inner = self.build(node.operand)
            return -inner if isinstance(node.op, ast.USub) else inner
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            left, right = self.build(node.left), self.build(node.right)
            if isinstance(node.op, ast.Add):
                return left + right
            if isinstance(node.op, ast.Sub):
                return left - right
            if isinstance(node.op, ast.Mult):
                return left * right
            if isinstance(node.op, ast.Div):
                if right == 0:
                    raise ExprSyntaxError("division by zero")
                return left / right
            return _power(left, right)
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                what = node.func.id if isinstance(node.func, ast.Name) else "an expression"
                allowed = ", ".join(sorted(FUNCTIONS))
                raise ExprSyntaxError(f"call of {what!r} is not allowed (functions: {allowed})")
            if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                raise ExprSyntaxError("function calls take plain positional arguments only")
            name = node.func.id
            lo, hi = ARITY.get(name, (1, 1))
            if not lo <= len(node.args) <= hi:
                raise ExprSyntaxError(f"{name}() takes {lo if lo == hi else f'{lo} to {hi}'} argument(s)")
            return FUNCTIONS[name](*[self.build(a) for a in node.args])
        raise ExprSyntaxError(f"{_describe(node)} is not allowed in an expression")


def _describe(node):
    kinds = {
        ast.Attribute: "attribute access", ast.Subscript: "subscripting", ast.Lambda: "a lambda",
        ast.JoinedStr: "an f-string", ast.Compare: "a comparison", ast.BoolOp: "and/or",
        ast.IfExp: "if/else", ast.List: "a list", ast.Tuple: "a tuple", ast.Dict: "a dict",
        ast.NamedExpr: "':='", ast.Starred: "'*'",
    }
    for kind, text in kinds.items():
        if isinstance(node, kind):
            return text
    if isinstance(node, ast.BinOp):
        return f"operator {type(node.op).__name__}"
    return type(node).__name__


def _tree(text):
    if not isinstance(text, str):
        if isinstance(text, bool) or not isinstance(text, (int, float)):
            raise ExprSyntaxError(f"expected a number or an expression, got {type(text).__name__}")
        return ast.Expression(body=ast.Constant(text))
    if len(text) > MAX_LENGTH:
        raise ExprSyntaxError(f"expression is longer than {MAX_LENGTH} characters")
    depth = 0
    for ch in text:
        depth += ch in "([{"
        depth -= ch in ")]}"
        if depth > MAX_DEPTH:
            raise ExprSyntaxError(f"brackets are nested deeper than {MAX_DEPTH}")
    if not text.strip():
        raise ExprSyntaxError("empty expression")
    try:
        return ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        raise ExprSyntaxError(f"not a valid expression: {text.strip()[:60]!r}") from None


def parse_expr(text, names):
    """Give the SymPy expression for ``text``; ``names`` maps identifiers to SymPy objects.

    Raises
    ------
    ExprSyntaxError
        For anything outside the whitelist, unknown names and oversized input.
    """
    tree = _tree(text)
    try:
        return _Builder(names).build(tree.body)
    except RecursionError:
        raise ExprSyntaxError("expression is nested too deeply") from None


def parse_inequality(text, names):
    """Give the margin of an inequality: an expression that is >= 0 exactly where it holds.

    ``a <= b`` and ``a < b`` give ``b - a``; ``a >= b`` and ``a > b`` give ``a - b``.
    A touching state (margin 0) counts as satisfied.
    """
    tree = _tree(text)
    body = tree.body
    if not isinstance(body, ast.Compare) or len(body.ops) != 1 or not isinstance(body.ops[0], _COMPARE):
        raise ExprSyntaxError("expected one inequality such as 'u <= 3'")
    builder = _Builder(names)
    try:
        left = builder.build(body.left)
        right = builder.build(body.comparators[0])
    except RecursionError:
        raise ExprSyntaxError("expression is nested too deeply") from None
    if isinstance(body.ops[0], (ast.Lt, ast.LtE)):
        return right - left
    return left - right
