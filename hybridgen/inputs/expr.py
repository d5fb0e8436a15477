"""A whitelist parser from expression text to SymPy: nothing in a model file is ever evaluated.

The text is parsed by :func:`ast.parse` (which builds a syntax tree and runs nothing) and the tree is
walked node by node; only numbers, known names, ``+ - * / **``, one comparison and the functions in
:data:`FUNCTIONS` are accepted.
"""

import ast
import math
import warnings

import sympy as sp

__all__ = ["FUNCTIONS", "COST_FUNCTIONS", "COST_TO_GO", "ExprSyntaxError", "parse_expr", "parse_inequality"]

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
# cost_to_go(x, y) and cost_to_go(x, y, theta): the run-time cost-to-go field (m), for running costs only
# (see hybridgen.world.explore; the heading is read when the field has heading layers)
COST_TO_GO = sp.Function("cost_to_go", real=True, nonnegative=True)
COST_FUNCTIONS = {**FUNCTIONS, "cost_to_go": COST_TO_GO}
ARITY = {"cost_to_go": (2, 3), "atan2": (2, 2), "min": (2, 8), "max": (2, 8)}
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
    def __init__(self, names, functions=None):
        self.names = names
        self.functions = FUNCTIONS if functions is None else functions
        self.count = 0

    def build(self, node):
        self.count += 1
        if self.count > MAX_NODES:
            raise ExprSyntaxError(f"expression has more than {MAX_NODES} terms")
        if isinstance(node, ast.Constant):
            value = _number(node.value)
        elif isinstance(node, ast.Name):
            if node.id in self.names:
                value = self.names[node.id]
            elif node.id in CONSTANTS:
                value = CONSTANTS[node.id]
            else:
                known = ", ".join(sorted(self.names)) or "none"
                raise ExprSyntaxError(f"unknown name {node.id!r} (known: {known})")
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            inner = self.build(node.operand)
            value = -inner if isinstance(node.op, ast.USub) else inner
        elif isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            left, right = self.build(node.left), self.build(node.right)
            if isinstance(node.op, ast.Add):
                value = left + right
            elif isinstance(node.op, ast.Sub):
                value = left - right
            elif isinstance(node.op, ast.Mult):
                value = left * right
            elif isinstance(node.op, ast.Div):
                if right == 0:
                    raise ExprSyntaxError("division by zero")
                value = left / right
            else:
                value = _power(left, right)
        elif isinstance(node, ast.Call):
            allowed = ", ".join(sorted(self.functions))
            if isinstance(node.func, ast.Attribute):  # x.f(), __import__("os").system(...)
                raise ExprSyntaxError(f"attribute access ('.{node.func.attr[:40]}') is not allowed "
                                      "in an expression")
            if not isinstance(node.func, ast.Name):  # f(1)(2), (lambda: 1)()
                raise ExprSyntaxError(f"only functions called by name are allowed (functions: {allowed})")
            if node.func.id not in self.functions:
                raise ExprSyntaxError(f"call of {node.func.id!r} is not allowed (functions: {allowed})")
            if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
                raise ExprSyntaxError("function calls take plain positional arguments only")
            name = node.func.id
            lo, hi = ARITY.get(name, (1, 1))
            if not lo <= len(node.args) <= hi:
                raise ExprSyntaxError(f"{name}() takes {lo if lo == hi else f'{lo} to {hi}'} argument(s)")
            value = self.functions[name](*[self.build(a) for a in node.args])
        else:
            raise ExprSyntaxError(f"{_describe(node)} is not allowed in an expression")
        return _checked(value)


_NOT_FINITE = (sp.zoo, sp.oo, -sp.oo, sp.nan, sp.I)


def _checked(value):
    """Refuse a (sub)expression that cannot become finite real C: 1/0, log(0), sqrt(-1), 1e400."""
    if value.is_Number:
        try:
            finite = math.isfinite(float(value))
        except (OverflowError, TypeError):
            finite = False
        if not finite:
            raise ExprSyntaxError(f"the number {sp.sstr(sp.N(value, 3))} is not a finite double")
    elif value.is_Pow and value.exp.is_Number and abs(value.exp) > MAX_EXPONENT:
        raise ExprSyntaxError(f"exponent {value.exp} is larger than {MAX_EXPONENT}")
    if value.has(*_NOT_FINITE) or (not value.free_symbols and value.is_extended_real is False):
        raise ExprSyntaxError(f"{sp.sstr(value)[:60]!r} is not a finite real number "
                              "(a division by zero, log(0) or the root of a negative number?)")
    return value


def _finite_constants(expr):
    """Refuse a constant part whose value is no finite double, e.g. exp(1000) in ``x * exp(1000)``.

    Evaluated once per largest constant subexpression, after the whole expression is built.
    """
    stack = [expr]
    while stack:
        part = stack.pop()
        if part.free_symbols:
            stack.extend(part.args)
            continue
        if part.is_Number:
            continue  # checked as it was built
        try:
            value = complex(part.evalf(17))
        except TypeError:  # no numeric value (an undefined function): nothing to check
            continue
        except (ValueError, ArithmeticError):
            value = complex("nan")
        if not (math.isfinite(value.real) and value.imag == 0):
            raise ExprSyntaxError(f"{sp.sstr(part)[:60]!r} does not evaluate to a finite double")
    return expr


def _build(builder, node):
    """Run the builder; SymPy's own complaints (e.g. min() of incomparable values) become ours."""
    try:
        return builder.build(node)
    except ExprSyntaxError:
        raise
    except RecursionError:
        raise ExprSyntaxError("expression is nested too deeply") from None
    except (ValueError, TypeError, ArithmeticError, MemoryError) as exc:
        text = " ".join(str(exc).split())[:80]
        raise ExprSyntaxError(f"cannot evaluate the expression: {text or type(exc).__name__}") from None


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
            kind = {dict: "a mapping", list: "a list", bool: "a boolean", type(None): "nothing"}.get(
                type(text), type(text).__name__)
            raise ExprSyntaxError(f"expected a number or an expression, got {kind}")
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
        with warnings.catch_warnings():  # "invalid decimal literal" and the like: errors here
            warnings.simplefilter("error")
            return ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError, Warning):
        raise ExprSyntaxError(f"not a valid expression: {text.strip()[:60]!r}") from None


def parse_expr(text, names, functions=None):
    """Give the SymPy expression for ``text``; ``names`` maps identifiers to SymPy objects.

    ``functions`` replaces :data:`FUNCTIONS` (the running cost also knows ``cost_to_go``).

    Raises
    ------
    ExprSyntaxError
        For anything outside the whitelist, unknown names and oversized input.
    """
    tree = _tree(text)
    return _finite_constants(_build(_Builder(names, functions), tree.body))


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
    left = _build(builder, body.left)
    right = _build(builder, body.comparators[0])
    margin = right - left if isinstance(body.ops[0], (ast.Lt, ast.LtE)) else left - right
    return _finite_constants(_checked(margin))
