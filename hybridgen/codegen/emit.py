"""Emit C99 for a solved model from the Jinja2 templates in ``templates/``.

Expressions are printed by SymPy's C99 printer with three changes: numbers are printed losslessly
(the shortest decimal that reads back as the same double), ``pi`` is a literal (``M_PI`` is not C99),
and ``sinc``/``fresnelc``/``fresnels`` call ``templates/hg_math.h``. Each function body is split
into inputs, common subexpressions (``hg_cN``) and outputs.

A model's ``<name>.c`` holds only what depends on the model (its modes, tables and dispatch); the
model-independent kernels are the fixed ``hg_runtime.c`` / ``hg_runtime.h``, which ``<name>.c``
includes, with ``hg_constants.h`` rendered from :mod:`hybridgen.codegen.constants`. All of them are
emitted beside the model's files, so ``generated/<name>/`` compiles on its own.
"""

import functools
import math
import re
import textwrap
from dataclasses import dataclass
from pathlib import Path

import jinja2
import numpy as np
import sympy as sp
from sympy.codegen.ast import float32
from sympy.codegen.ast import real as real_type
from sympy.printing.c import C99CodePrinter

from hybridgen import __version__
from hybridgen.codegen.constants import COMMAND, MAX_SEGMENTS, REALS, STATUS, c_literals, gauss_legendre
from hybridgen.model.system import TIME
from hybridgen.resources import TEMPLATE_DIR
from hybridgen.solve.bound import cost_bound

__all__ = ["emit_model", "GeneratedCode", "c_expression", "FIXED_FILES"]

MATH_HEADER = "hg_math.h"          # sinc and the Fresnel integrals
RUNTIME_HEADER = "hg_runtime.h"    # what the runtime needs from a model
RUNTIME_SOURCE = "hg_runtime.c"    # the model-independent kernels
CONSTANTS_HEADER = "hg_constants.h"  # rendered from hybridgen.codegen.constants
FIXED_FILES = (MATH_HEADER, RUNTIME_HEADER, RUNTIME_SOURCE)  # copied from templates/ as they are


class _Printer(C99CodePrinter):
    """SymPy's C99 printer, with lossless numbers and hybridgen's runtime functions."""

    def _number(self, value):
        text = repr(float(value))
        if text in ("inf", "-inf", "nan"):
            raise ValueError(f"non-finite constant {value} in an expression")
        return text if ("." in text or "e" in text) else text + ".0"

    def _print_Integer(self, expr):
        return self._number(expr)

    def _print_Rational(self, expr):
        return self._number(expr)

    def _print_Float(self, expr):
        return self._number(expr)

    def _print_Pi(self, expr):
        return self._number(math.pi)

    def _print_Exp1(self, expr):
        return self._number(math.e)

    def _print_sinc(self, expr):
        return f"hg_sinc({self._print(expr.args[0])})"

    def _print_fresnelc(self, expr):
        return f"hg_fresnel_c({self._print(expr.args[0])})"

    def _print_fresnels(self, expr):
        return f"hg_fresnel_s({self._print(expr.args[0])})"

    def _print_Function(self, expr):
        if expr.func.__name__ == "cost_to_go":  # cost_to_go(x, y) reads no heading: 0 stands in
            args = [self._print(a) for a in expr.args] + ([] if len(expr.args) == 3 else [self._number(0)])
            return f"hg_field_value(env, {', '.join(args)})"
        return super()._print_Function(expr)


class _FloatPrinter(_Printer):
    """The printer for float C: every number the nearest float, with its ``f`` suffix, and the
    float functions of <math.h> (``sinf``...)."""

    def __init__(self):
        super().__init__({"type_aliases": {real_type: float32}})

    def _number(self, value):
        single = np.float32(float(super()._number(value)))  # the double's checks first
        if not np.isfinite(single):
            raise ValueError(f"constant {value} does not fit a float")
        text = str(single)
        return (text if ("." in text or "e" in text) else text + ".0") + "f"


_PRINTERS = {"double": _Printer(), "float": _FloatPrinter()}
for _printer in _PRINTERS.values():
    _printer.math_macros = {}  # no M_PI_4 and friends: they are not C99


def c_expression(expr, real="double"):
    """Give the C99 text of a SymPy expression, its numbers in the real type ``real``."""
    return _PRINTERS[real].doprint(expr)


def formula(expr, initial=()):
    """Give a one-line SymPy rendering of ``expr`` safe inside a C comment.

    Symbols in ``initial`` are shown with a trailing 0 (initial values of a dwell).
    """
    expr = sp.sympify(expr)
    if initial:
        expr = expr.xreplace({s: sp.Symbol(s.name + "0") for s in initial})
    return sp.sstr(expr).replace("*/", "* /").replace("/*", "/ *")


def wrap_comment(text, indent=" * ", width=100):
    """Wrap ``text`` into comment lines."""
    return "\n".join(textwrap.wrap(text, width=width, initial_indent=indent,
                                   subsequent_indent=indent + "    ", break_long_words=True,
                                   break_on_hyphens=False)) or indent.rstrip()


@dataclass
class Body:
    """A function body: unpacked inputs, CSE temporaries and output assignments, as C lines.

    ``unused`` lists the function's array arguments the body never reads (cast to void).
    """
    lines: list
    ops: int
    unused: list


def _function_body(outputs, targets, unpack, out="hg_out", arrays=("hg_p",), real="double"):
    """Print ``targets[i] = outputs[i]`` with common subexpressions eliminated.

    ``unpack`` maps each symbol that may appear to the C expression that reads it
    (e.g. ``x -> hg_x0[0]``); only the symbols used are unpacked. ``arrays`` names arrays the
    function has even when ``unpack`` reads none of them (a model without parameters); ``real``
    is the type of the numbers (``double`` or ``float``).
    """
    outputs = [sp.sympify(e) for e in outputs]
    temps, reduced = sp.cse(outputs, symbols=sp.numbered_symbols("hg_c"), optimizations=None,
                            order="canonical")
    used = set()
    for e in reduced:
        used |= e.free_symbols
    for _, e in temps:
        used |= e.free_symbols
    lines = []
    inputs = [s for s in unpack if s in used and unpack[s] != s.name]
    if inputs:
        lines.append("/* inputs */")
        lines.extend(f"const hg_real {s.name} = {unpack[s]};" for s in inputs)
    if temps:
        lines.append("/* intermediate terms */")
        lines.extend(f"const hg_real {sym.name} = {c_expression(e, real)};" for sym, e in temps)
    ops = int(sum(sp.count_ops(e) for _, e in temps) + sum(sp.count_ops(e) for e in reduced))
    lines.append(f"/* outputs ({ops} operations) */")
    lines.extend(f"{target} = {c_expression(e, real)};" for target, e in zip(targets, reduced))
    sources = sorted({unpack[s].split("[")[0] for s in unpack} | set(arrays))
    read = {unpack[s].split("[")[0] for s in inputs} | ({"t"} if any(s.name == "t" for s in used) else set())
    unused = [f"(void){name};" for name in sources if name not in read]
    if not targets:
        unused.append(f"(void){out};")
    return Body(unused + lines, ops, unused)


def _margin_body(rows, scalar_exprs, scalar_targets, read_x, params, real):
    """The body of ``margins_<mode>(hg_x, env, hg_out)``: wall clearances, then scalar margins."""
    read_env_p = {p: f"env->params[{i}]" for i, p in enumerate(params)}
    scalar = _function_body(scalar_exprs, scalar_targets, {**read_x, **read_env_p}, arrays=(), real=real)
    collision = [f"hg_out[{r['k']}] = hg_body_margin(hg_x, env);" for r in rows if r["collision"]]
    lines = [ln for ln in scalar.lines if not ln.startswith("(void)")]
    voids = []
    if not collision:
        voids += [ln for ln in scalar.unused if ln == "(void)hg_x;"]
        if all(ln.startswith("(void)") or "env->" not in ln for ln in lines):
            voids.append("(void)env;")
    if not rows:
        voids.append("(void)hg_out;")
    return Body(voids + collision + lines, scalar.ops, voids)


@dataclass
class GeneratedCode:
    """The emitted files of one model (name -> text), the cffi declarations, and each mode's
    functions as they stand in ``<name>.c`` (mode name -> text)."""
    name: str
    files: dict
    cdef: str
    mode_code: dict


_DECL_COMMENT = re.compile(r"^(\s+\S.*?;)\s+(/\*.*)$")  # a struct field and its trailing comment


def _align_comments(text):
    """Line up the trailing comments of the fields of each struct in ``text`` (two spaces past the
    longest field that has one), continuation lines of a comment kept under its first."""
    out, block = [], None
    for line in text.splitlines(keepends=True):
        if line.startswith("typedef struct {"):
            block = []
            out.append(line)
            continue
        if block is not None:
            if line.startswith("}"):
                out.extend(_aligned(block))
                out.append(line)
                block = None
            else:
                block.append(line)
            continue
        out.append(line)
    return "".join(out)


def _aligned(lines):
    width = max((len(m.group(1)) for ln in lines if (m := _DECL_COMMENT.match(ln.rstrip("\n")))), default=0)
    result, open_comment = [], False
    for ln in lines:
        m = _DECL_COMMENT.match(ln.rstrip("\n"))
        if m:
            result.append(m.group(1).ljust(width + 2) + m.group(2) + "\n")
            open_comment = "*/" not in m.group(2)
        elif open_comment:  # a comment's next line: under its first word
            result.append(" " * (width + 5) + ln.lstrip())
            open_comment = "*/" not in ln
        else:
            result.append(ln)
    return result


def _safe_filename(path):
    return re.sub(r"[^A-Za-z0-9_.-]", "?", Path(path).name)


def emit_model(solution, real="double", max_segments=MAX_SEGMENTS):
    """Render the C sources of a solved model.

    ``real`` is the C type of states, times and margins (``double`` or ``float``: the tolerances
    of hg_constants.h follow it); ``max_segments`` the longest trace the search returns
    (:func:`~hybridgen.codegen.constants.max_segments_for` gives it for a horizon and t_min).

    Returns
    -------
    GeneratedCode
        ``<name>.h``, ``<name>.c``, ``hg_constants.h`` and the fixed files (:data:`FIXED_FILES`),
        plus the cffi declarations.
    """
    model = solution.model
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
                             trim_blocks=True, lstrip_blocks=True, autoescape=False)
    if real not in REALS:
        raise ValueError(f"real must be one of {', '.join(REALS)}, not {real!r}")
    env.filters["c"] = functools.partial(c_expression, real=real)
    function_body = functools.partial(_function_body, real=real)
    states = model.state_symbols
    params = model.parameter_symbols
    read_x0 = {s: f"hg_x0[{i}]" for i, s in enumerate(states)}
    read_x = {s: f"hg_x[{i}]" for i, s in enumerate(states)}
    read_p = {p: f"hg_p[{i}]" for i, p in enumerate(params)}
    n = len(states)
    nodes, weights = gauss_legendre()

    modes = []
    max_margins = max([len(ms.margins) for ms in solution.modes] + [1])
    for ms in solution.modes:
        mode = ms.mode
        info = {
            "name": mode.name, "index": mode.index, "line": mode.line,
            "values": "; ".join(f"{inp} = {label} at line {line}" for inp, label, line in mode.value_lines),
            "inputs": ", ".join(f"{k} = {formula(v)}" for k, v in sorted(mode.inputs.items())),
            "closed": ms.flow is not None, "method": ms.method, "cost_method": ms.cost_method,
            "rhs": [f"{s.name}' = {formula(f)}" for s, f in zip(states, ms.rhs)],
        }
        if ms.flow is not None:
            info["flow_formula"] = [f"{s.name}(t) = {formula(f, states)}" for s, f in zip(states, ms.flow)]
            info["flow"] = function_body(ms.flow, [f"hg_out[{i}]" for i in range(n)],
                                         {TIME: "t", **read_x0, **read_p})
        else:
            info["rhs_body"] = function_body(
                list(ms.rhs) + [ms.running_cost], [f"hg_dx[{i}]" for i in range(n + 1)],
                {**read_x, **read_p})
        margin_rows, scalar_exprs, scalar_targets = [], [], []
        for k, ((inv, m), rate) in enumerate(zip(ms.margins, ms.rates)):
            row = {"k": k, "collision": inv.is_collision, "where": inv.where, "line": inv.line,
                   "forced": -1 if inv.forced is None else model.mode_index(inv.forced),
                   "forced_name": inv.forced or "",
                   "formula": "body vs walls" if inv.is_collision else f"{formula(m)} >= 0",
                   "rate": formula(rate)}
            margin_rows.append(row)
            if not inv.is_collision:
                scalar_exprs.append(m)
                scalar_targets.append(f"hg_out[{k}]")
        info["margins"] = margin_rows
        info["margin_body"] = _margin_body(margin_rows, scalar_exprs, scalar_targets, read_x, params, real)
        info["rate_body"] = function_body(list(ms.rates), [f"hg_out[{k}]" for k in range(len(ms.rates))],
                                          {**read_x, **read_p})
        if ms.sweep_accel is not None:
            info["accel_formula"] = formula(ms.sweep_accel)
            info["accel_body"] = function_body([ms.sweep_accel], ["hg_a"], {**read_x, **read_p})
        info["cost_formula"] = formula(ms.running_cost)
        info["cost_body"] = function_body([ms.running_cost], ["hg_g"], {**read_x, **read_p})
        if ms.cost_integral is not None:
            info["cost_integral_formula"] = formula(ms.cost_integral, states)
            info["cost_integral"] = function_body([ms.cost_integral], ["hg_J"],
                                                  {TIME: "t", **read_x0, **read_p})
        modes.append(info)

    successors, successor_lines = [], []
    for mode in model.modes:
        succ = model.successors(mode)
        successors.append([model.mode_index(tr.target) for tr in succ])
        lines = sorted({tr.line for tr in succ if tr.line is not None})
        successor_lines.append(f"line{'s' if len(lines) > 1 else ''} {', '.join(map(str, lines))}" if lines else "")
    special = []
    for tr in model.transitions:
        if tr.guard is None and not tr.reset:
            continue
        entry = {"from": model.mode_index(tr.source), "to": model.mode_index(tr.target),
                 "from_name": tr.source, "to_name": tr.target, "line": tr.line,
                 "guard": None, "reset": None}
        if tr.guard is not None:  # as written in the model (a comment-safe copy), with its line
            entry["guard_text"] = tr.guard_text.replace("*/", "* /")
            entry["guard_line"] = tr.guard_line
            entry["guard"] = function_body([tr.guard], ["hg_g"], {**read_x, **read_p})
        if tr.reset:
            index = {s.name: i for i, s in enumerate(model.states)}
            entry["reset_formula"] = "; ".join(f"{k} := {formula(v)}" for k, v in tr.reset.items())
            entry["reset"] = function_body(list(tr.reset.values()),
                                           [f"hg_out[{index[k]}]" for k in tr.reset],
                                           {**read_x, **read_p})
        special.append(entry)

    body = model.body
    geometry = None
    if model.has_collision:
        index = {s.name: i for i, s in enumerate(model.states)}
        corners = body.exact_corners
        geometry = {
            "pose": [index[nm] for nm in body.pose], "pose_names": list(body.pose),
            "x_back": c_expression(corners[0][0], real), "x_front": c_expression(corners[1][0], real),
            "y_right": c_expression(corners[0][1], real), "y_left": c_expression(corners[2][1], real),
            "length": repr(body.length), "width": repr(body.width), "rear": repr(body.rear_offset),
            "radius": repr(float(sp.sqrt(max(cx ** 2 + cy ** 2 for cx, cy in corners)))),
        }

    bound = cost_bound(model, [ms.rhs for ms in solution.modes]) if geometry is not None else None
    cost_lower = None
    if bound is not None:
        least_weight = sp.Min(*bound.weights) if bound.weights else sp.Integer(1)
        cost_lower = {
            "text": f"g >= {formula(bound.c)} |({body.pose[0]}, {body.pose[1]}) - ({formula(bound.a)}, "
                    f"{formula(bound.b)})|^2 while {formula(least_weight)} >= 0; the pose point moves at most "
                    f"{formula(sp.Max(*bound.speeds))} m/s in every mode",
            "body": function_body([bound.c, bound.a, bound.b, sp.Max(*bound.speeds), least_weight],
                                  [f"hg_out[{i}]" for i in range(5)], read_p),
        }

    terminal = None
    if model.terminal is not None:
        terminal = {"formula": formula(model.terminal),
                    "body": function_body([model.terminal], ["hg_phi"], {**read_x, **read_p})}
    costs = [sp.sympify(ms.running_cost) for ms in solution.modes] + [sp.sympify(model.terminal or 0)]
    context = {
        "name": model.name, "NAME": model.name.upper(), "version": __version__,
        "cost_lower": cost_lower, "terminal": terminal,
        "source": _safe_filename(model.path), "n_states": n, "n_params": len(params),
        "n_modes": len(model.modes), "max_margins": max_margins, "max_segments": max_segments, "real": real,
        "states": [s.name for s in model.states],
        "params": [p.name + (f" ({p.sign})" if p.sign else "") for p in model.parameters],  # the API's comment
        "modes": modes, "successors": successors, "successor_lines": successor_lines, "special": special,
        "geometry": geometry,
        "max_step": repr(model.max_step), "math_header": MATH_HEADER, "runtime_header": RUNTIME_HEADER,
        "runtime_source": RUNTIME_SOURCE, "status": STATUS, "command": COMMAND,
        "safe_mode": -1 if model.safe_mode is None else model.mode_index(model.safe_mode), "c": c_literals(),
        "quadrature": [(repr(float(x)), repr(float(w))) for x, w in zip(nodes, weights)],
        "wrap": wrap_comment,
        "uses_field": any(f.func.__name__ == "cost_to_go" for g in costs for f in g.atoms(sp.Function)),
    }
    mode_template = env.get_template("mode.c.jinja")
    context["mode_code"] = {m["name"]: mode_template.render(**context, m=m) for m in modes}
    api = _align_comments(env.get_template("api.h.jinja").render(**context))
    context["api"] = api
    files = {
        f"{model.name}.h": env.get_template("model.h.jinja").render(**context),
        f"{model.name}.c": env.get_template("model.c.jinja").render(**context),
        CONSTANTS_HEADER: env.get_template(CONSTANTS_HEADER + ".jinja").render(**context),
        **{fname: (TEMPLATE_DIR / fname).read_text() for fname in FIXED_FILES},
    }
    return GeneratedCode(model.name, files, api, context["mode_code"])
