"""The numbers that the emitted C and the Python around it must agree on, in one place.

:func:`~hybridgen.codegen.emit.emit_model` renders them into ``hg_constants.h`` (template
``hg_constants.h.jinja``) and into each model's public header; the reference predictors, the
reference search and the scenario checks import them from here. The longest dwell is the model
file's limit (:data:`hybridgen.model.system.MAX_SECONDS`, checked when a model is read) and is only
passed on here; the clearance cap, which the C takes as an argument, is the kernels' wrapper's default.
"""

import numpy as np

from hybridgen.model.system import MAX_SECONDS

__all__ = ["STATUS", "COMMAND", "MAX_SEGMENTS", "MAX_HORIZON_DWELLS", "T_LIMIT", "RK4_MAX_STEPS", "DWELL_EPS",
           "TTV_TOL", "TTV_MAX_EVALS", "TTV_STACK", "QUAD_PANEL", "QUAD_NODES", "TOUCH_EPS",
           "gauss_legendre", "c_literals"]

# What every kernel returns: <NAME>_<code> in the model's header, HG_<code> in the runtime.
STATUS = {"OK": 0, "UNRESOLVED": 1, "TRUNCATED": 2, "PENDING": 3,
          "ERR_MODE": -1, "ERR_NULL": -2, "ERR_NONFINITE": -3, "ERR_ARG": -4}

# What a controller step commands (<NAME>_CMD_<code>, HG_CMD_<code>): the first segment of a trace
# found in its budget, the rest of the last trace, the safe mode, or nothing (every trace blocked).
COMMAND = {"DECIDED": 0, "FALLBACK": 1, "SAFE": 2, "BLOCKED": 3}

MAX_SEGMENTS = 64              # longest trace the search returns (dwell segments)
MAX_HORIZON_DWELLS = MAX_SEGMENTS - 1  # horizon / t_min may be at most this (one segment to spare)
T_LIMIT = MAX_SECONDS          # s, longest dwell a kernel accepts (the model file's limit)
RK4_MAX_STEPS = 10000000.0     # RK4 steps one dwell may take
DWELL_EPS = 1e-12              # s: a dwell this close to t_min or to the horizon reaches it
TTV_TOL = 1e-10                # s, width of the final bracket around a violation
TTV_MAX_EVALS = 3000           # state evaluations before time_to_violation gives up (conservatively)
TTV_STACK = 80                 # open intervals; the bisection depth stays below 64
QUAD_PANEL = 0.5               # s, longest Gauss-Legendre panel of a segment cost
QUAD_NODES = 8                 # Gauss-Legendre points per panel
TOUCH_EPS = 4 * 2.220446049250313e-16  # a clearance within this times the coordinates' size touches


def gauss_legendre():
    """Give the Gauss-Legendre nodes and weights on [-1, 1] (QUAD_NODES of each, NumPy arrays)."""
    return np.polynomial.legendre.leggauss(QUAD_NODES)


def c_literals():
    """Give each constant hg_constants.h defines as its C literal, by name (the template lists them)."""
    return {
        "MAX_SEGMENTS": str(MAX_SEGMENTS), "MAX_HORIZON_DWELLS": str(MAX_HORIZON_DWELLS),
        "T_LIMIT": repr(float(T_LIMIT)), "RK4_MAX_STEPS": repr(float(RK4_MAX_STEPS)), "DWELL_EPS": repr(DWELL_EPS),
        "TTV_TOL": repr(TTV_TOL), "TTV_MAX_EVALS": str(TTV_MAX_EVALS), "TTV_STACK": str(TTV_STACK),
        "QUAD_PANEL": repr(QUAD_PANEL), "QUAD_NODES": str(QUAD_NODES), "TOUCH_EPS": repr(TOUCH_EPS),
    }
