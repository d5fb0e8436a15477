/*
 * hg_runtime.h -- what the model-independent kernels of hg_runtime.c need from a model, and the
 * runtime functions a model's own code calls. Part of hybridgen; the same for every model.
 *
 * The runtime is compiled inside each model's translation unit: <name>.c describes the model,
 * includes this header, defines its modes, tables and dispatch, then includes hg_runtime.c, and
 * ends with its public functions, which forward to the hg_ functions there. Every runtime symbol
 * is static, so any number of models link into one program without a clash (and models emitted by
 * different hybridgen versions never share a runtime), array sizes are compile-time constants,
 * and the compiler sees the model's flow and margins where the search calls them. hg_runtime.c is
 * not compiled on its own.
 *
 * Before this header, the model's C defines (all at file scope):
 *   typedefs   hg_env, hg_search_opts, hg_trace    the model's public structs (fields of api.h.jinja)
 *   macros     N_STATES, N_PARAMS, N_MODES, MAX_MARGINS, MAX_SEGMENTS   the model's sizes
 *              RK4_MAX_STEP                        s, the longest RK4 step of a mode without closed form
 *              HG_WITH_BODY, HG_WITH_RK4, HG_WITH_QUADRATURE, HG_WITH_FIELD, HG_WITH_COST_BOUND,
 *              HG_WITH_TERMINAL                    0 or 1: the parts used
 *   with HG_WITH_BODY, the rectangular body in its own frame (origin at the pose point, x along the
 *   heading) and where the pose is in the state:
 *              static const double X_BACK, X_FRONT, Y_RIGHT, Y_LEFT, BODY_RADIUS   (m)
 *              macros POSE_X, POSE_Y, POSE_THETA   state indices
 * Before hg_runtime.c, it defines its tables and the dispatch over its modes:
 *   static const int N_MARGINS[N_MODES]                    invariants per mode
 *   static const int FORCED[N_MODES][MAX_MARGINS]          mode forced when margin k fails, or -1
 *   static const int SUCCESSORS[N_MODES][N_MODES + 1]      delta from q, the self transition first, -1 ends
 *   static const int COLLISION[N_MODES][MAX_MARGINS]       (with HG_WITH_BODY) 1 for no_collision
 *   static void flow_any(int mode, const double *x0, double t, const hg_env *env, double *x)
 *   static void margins_any(int mode, const double *x, const hg_env *env, double *m)
 *   static void rates_any(int mode, const double *x, const double *p, double *bound)   |dm/dt| <= bound
 *   static double accel_any(int mode, const double *x, const double *p)   (with HG_WITH_BODY)
 *   static double segment_cost_any(int mode, const double *x0, double t, const hg_env *env)
 *   static int transition_any(int from, int to, const double *x, const double *p, double *x_out)
 * and with HG_WITH_COST_BOUND (1 when the running cost has the form hybridgen/solve/bound.py states):
 *   static void cost_bound_terms(const double *p, double *out)   c, a, b, v and the least residual weight
 * and with HG_WITH_TERMINAL (the model has a terminal cost, >= 0 for the bounds of the search to hold):
 *   static double terminal_cost(const double *x, const hg_env *env)   phi(x) at the end of a trace
 *
 * Only <math.h>, <float.h> and <stddef.h>; no allocation; no mutable globals. hybridgen copies this file
 * unchanged from templates/ into every generated/<name>/: edit templates/hg_runtime.h, not a copy.
 */
#ifndef HG_RUNTIME_H
#define HG_RUNTIME_H

#include <stddef.h>

#include "hg_math.h"       /* hg_real, HG_R and the <math.h> functions in that type */
#include "hg_constants.h"

#define HG_INT_LIMIT ((int)(~0u >> 1))  /* INT_MAX, without <limits.h> */
#define MAX_HORIZON_DWELLS (MAX_SEGMENTS - 1)  /* horizon / t_min may be at most this: one segment to spare */

#if HG_WITH_BODY
/* no_collision margin of the body at state x: min over walls of the signed clearance (m). */
static hg_real hg_body_margin(const hg_real *x, const hg_env *env);
#endif

#if HG_WITH_FIELD
/* cost_to_go(x, y): the cost-to-go grid of env, interpolated. */
static hg_real hg_field_value(const hg_env *env, hg_real x, hg_real y, hg_real theta);
#endif

#if HG_WITH_RK4
typedef void (*hg_rhs_fn)(const hg_real *x, const hg_env *env, hg_real *dx);

/* x_out, J = the state and the running cost after t seconds of x' = f(x), J' = g(x), by RK4. */
static void hg_integrate_rk4(hg_rhs_fn f, const hg_real *x0, hg_real t, const hg_env *env, hg_real *x_out,
                             hg_real *J);
#endif

#endif /* HG_RUNTIME_H */
