/* test_runtime.c: the model-independent kernels of templates/hg_runtime.c, tested once, on a mock
 * model written here (not emitted by hybridgen): a rectangular body with pose (x, y, theta) that
 * drives straight, turns left on a unit circle or stands still, must keep x <= X_WALL (forced to
 * stop when it reaches it) and must not touch the walls.
 *
 *     gcc -std=c99 -g -O1 -fsanitize=address,undefined -fno-sanitize-recover=all \
 *         -I generated/wheeled_car tests/c/test_runtime.c -o test_runtime -lm
 *
 * (any generated/<name>/ folder holds the same hg_runtime.c, hg_runtime.h and hg_constants.h;
 * `make sanitize` and tests/test_sanitize.py run it). Each result is compared with an independent
 * reference: the geometry with dense sampling of the body's outline and of the wall, the first
 * violation with a fine scan of the margins along the flow, the branch-and-bound search with an
 * exhaustive enumeration of the traces. Prints one line per failed check and ends with
 * "runtime: N passed, M failed"; exit status 1 on failure.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* ---------------------------------------------------------------------------------------------
 * The mock model, as hg_runtime.h asks for it */
typedef struct {
    const double *params;
    const double *walls;
    int n_walls;
    double safety;
    double clearance_cap;
    const int *cell_start;
    const int *cell_walls;
    int grid_nx;
    int grid_ny;
    double grid_x0;
    double grid_y0;
    double grid_cell;
    const double *field;
    int field_nx;
    int field_ny;
    int field_nk;
    double field_x0;
    double field_y0;
    double field_h;
} hg_env;

typedef struct {
    double horizon;
    double t_min;
    double t_max;
    long max_nodes;
    int bound;
    long max_evals;
    double deadline;
    double (*clock)(void);
} hg_search_opts;

#define N_STATES 3
#define N_PARAMS 1   /* v, the speed (m/s) */
#define N_MODES 3    /* 0 straight, 1 left (unit turn rate), 2 stop */
#define MAX_MARGINS 2
#define RK4_MAX_STEP 0.01
#define HG_WITH_BODY 1
#define HG_WITH_RK4 1
#define HG_WITH_QUADRATURE 1
#define HG_WITH_FIELD 1
#define HG_WITH_COST_BOUND 1
#define HG_WITH_TERMINAL 1
#define POSE_X 0
#define POSE_Y 1
#define POSE_THETA 2
#define MAX_SEGMENTS 64                        /* longest trace (the model's C derives it) */

#include "hg_math.h"  /* hg_real (double here) and HG_R, which hg_constants.h uses */
#include "hg_constants.h"

typedef struct {
    int n_segments;
    int modes[MAX_SEGMENTS];
    double dwells[MAX_SEGMENTS];
    int forced_next;
    double cost;
    long explored;
    long blocked;
    long pruned;
    long nodes;
} hg_trace;

typedef struct {
    int q;
    double lower;
    double xr[N_STATES];
} hg_candidate;

typedef struct {
    int prev, forced, n, next;
    double elapsed, cost;
    double x[N_STATES];
    hg_candidate cand[N_MODES + 1];
} hg_frame;

typedef struct {
    double a, b;
    double xa[N_STATES], xb[N_STATES];
    double ma[MAX_MARGINS], mb[MAX_MARGINS], la[MAX_MARGINS], lb[MAX_MARGINS];
} hg_interval;

typedef struct {
    hg_frame frames[MAX_SEGMENTS];
    hg_interval intervals[TTV_STACK];
    int depth;
    int modes[MAX_SEGMENTS];
    double dwells[MAX_SEGMENTS];
    int forced_first;
    int hint[MAX_SEGMENTS];
    int n_hint;
    int ttv_top;
    long ttv_evals;
    long evals;
    int expired;
    double stop_at;
    double cost_bound[4];
    hg_trace best;
} hg_workspace;

typedef struct {
    hg_search_opts search;
    double t_run;
    int safe_mode;
} hg_controller_opts;

typedef struct {
    int status, from_mode, to_mode;
    double dwell;
    int forced, forced_next, truncated;
    hg_trace trace;
} hg_command;

typedef struct {
    const hg_env *env;
    const hg_controller_opts *opts;
    hg_workspace *ws;
    int last_to;
    double last_now, last_dwell;
    int last_forced_next;
    double plan_start;
    hg_trace plan;
    long steps, truncated, fallbacks, safe_stops;
} hg_controller;

static hg_workspace workspace;  /* the tests' one workspace (a test program may have globals) */

static const double X_BACK = -0.1, X_FRONT = 0.3, Y_RIGHT = -0.1, Y_LEFT = 0.1;
static const double BODY_RADIUS = 0.31622776601683794;  /* |(0.3, 0.1)| */
static const double X_WALL = 2.0;                       /* the scalar invariant x <= X_WALL */
static const double GOAL_X = 1.5, GOAL_Y = 1.0;

#include "hg_runtime.h"

static const int N_MARGINS[N_MODES] = {2, 2, 1};
static const int FORCED[N_MODES][MAX_MARGINS] = {{-1, 2}, {-1, 2}, {-1, -1}};
static const int SUCCESSORS[N_MODES][N_MODES + 1] = {{0, 1, 2, -1}, {1, 0, 2, -1}, {2, 0, 1, -1}};
static const int COLLISION[N_MODES][MAX_MARGINS] = {{1, 0}, {1, 0}, {1, 0}};

static void flow_any(int mode, const double *x0, double t, const hg_env *env, double *x)
{
    const double v = env->params[0];
    switch (mode) {
    case 0:
        x[0] = x0[0] + v * t * cos(x0[2]);
        x[1] = x0[1] + v * t * sin(x0[2]);
        x[2] = x0[2];
        break;
    case 1:  /* theta' = 1: the pose point runs on a circle of radius v */
        x[0] = x0[0] + v * (sin(x0[2] + t) - sin(x0[2]));
        x[1] = x0[1] - v * (cos(x0[2] + t) - cos(x0[2]));
        x[2] = x0[2] + t;
        break;
    default:
        x[0] = x0[0];
        x[1] = x0[1];
        x[2] = x0[2];
        break;
    }
}

static void margins_any(int mode, const double *x, const hg_env *env, double *m)
{
    m[0] = hg_body_margin(x, env);
    if (mode != 2) {
        m[1] = X_WALL - x[0];
    }
}

/* |d margin / dt|: a body point moves at most at v + |theta'| BODY_RADIUS; x at most at v. */
static void rates_any(int mode, const double *x, const double *p, double *bound)
{
    (void)x;
    bound[0] = (mode == 2) ? 0.0 : p[0] + ((mode == 1) ? BODY_RADIUS : 0.0);
    bound[1] = (mode == 2) ? 0.0 : p[0];
}

/* |acceleration| of a body point: v theta'^2 + theta'^2 BODY_RADIUS while turning, else 0. */
static double accel_any(int mode, const double *x, const double *p)
{
    (void)x;
    return (mode == 1) ? p[0] + BODY_RADIUS : 0.0;
}

/* g >= |(x, y) - (GOAL_X, GOAL_Y)|^2 (the field is never negative); the pose moves at most v. */
static void cost_bound_terms(const double *p, double *out)
{
    out[0] = 1.0;
    out[1] = GOAL_X;
    out[2] = GOAL_Y;
    out[3] = p[0];
    out[4] = 1.0;
}

/* g = (x - GOAL_X)^2 + (y - GOAL_Y)^2 + field(x, y), by the runtime's Gauss-Legendre nodes. */
static double running_cost(const double *x, const hg_env *env)
{
    return (x[0] - GOAL_X) * (x[0] - GOAL_X) + (x[1] - GOAL_Y) * (x[1] - GOAL_Y)
           + hg_field_value(env, x[0], x[1], 0.0);
}

static double segment_cost_any(int mode, const double *x0, double t, const hg_env *env)
{
    const int panels = (t > QUAD_PANEL) ? (int)ceil(t / QUAD_PANEL) : 1;
    const double h = t / panels;
    double x[N_STATES], J = 0.0;
    int i, k;
    for (i = 0; i < panels; ++i) {
        for (k = 0; k < QUAD_NODES; ++k) {
            flow_any(mode, x0, h * (i + 0.5 + 0.5 * HG_GL_NODE[k]), env, x);
            J += 0.5 * h * HG_GL_WEIGHT[k] * running_cost(x, env);
        }
    }
    return J;
}

/* phi = |(x, y) - (0, 1)|^2 / 2 at the end of a trace that reaches the horizon. */
static double terminal_cost(const double *x, const hg_env *env)
{
    (void)env;
    return 0.5 * (x[0] * x[0] + (x[1] - 1.0) * (x[1] - 1.0));
}

/* Every transition is enabled; leaving stop turns the heading by a quarter turn (an action). */
static int transition_any(int from, int to, const double *x, const double *p, double *x_out)
{
    int i;
    (void)p;
    for (i = 0; i < N_STATES; ++i) {
        x_out[i] = x[i];
    }
    if (from == 2 && to != 2) {
        x_out[2] = x[2] + 0.7853981633974483;  /* pi / 4 */
    }
    return 1;
}

/* the straight mode's right-hand side with J' = g, for the RK4 integrator */
static void rhs_straight(const double *x, const hg_env *env, double *dx)
{
    dx[0] = env->params[0] * cos(x[2]);
    dx[1] = env->params[0] * sin(x[2]);
    dx[2] = 0.0;
    dx[3] = running_cost(x, env);
}

#include "hg_runtime.c"

/* ---------------------------------------------------------------------------------------------
 * Checks */
static long n_pass, n_fail;

#define CHECK(ok, ...)                                                                 \
    do {                                                                               \
        if (ok) {                                                                      \
            ++n_pass;                                                                  \
        } else {                                                                       \
            ++n_fail;                                                                  \
            printf("FAIL line %d: ", __LINE__);                                        \
            printf(__VA_ARGS__);                                                       \
            printf("\n");                                                              \
        }                                                                              \
    } while (0)

static unsigned long rng = 12345u;

static double uniform(double lo, double hi)  /* a small LCG: the same numbers on every machine */
{
    rng = (rng * 1103515245u + 12345u) & 0x7fffffffu;
    return lo + (hi - lo) * (double)rng / 2147483648.0;
}

static const double PARAMS[N_PARAMS] = {0.8};

static hg_env plain_env(const double *walls, int n_walls)
{
    hg_env env;
    env.params = PARAMS;
    env.walls = walls;
    env.n_walls = n_walls;
    env.safety = 0.0;
    env.clearance_cap = 2.0;
    env.cell_start = NULL;
    env.cell_walls = NULL;
    env.grid_nx = env.grid_ny = 0;
    env.grid_x0 = env.grid_y0 = env.grid_cell = 0.0;
    env.field = NULL;
    env.field_nk = 1;
    env.field_nx = env.field_ny = 0;
    env.field_x0 = env.field_y0 = env.field_h = 0.0;
    return env;
}

/* Distance from the point C to the segment w: the nearest point of the line, clamped to the ends. */
static double distance_to_wall(double cx, double cy, const double *w)
{
    const double ex = w[2] - w[0], ey = w[3] - w[1];
    const double len2 = ex * ex + ey * ey;
    const double s = (len2 > 0.0) ? fmin(fmax(((cx - w[0]) * ex + (cy - w[1]) * ey) / len2, 0.0), 1.0) : 0.0;
    return sqrt((w[0] + s * ex - cx) * (w[0] + s * ex - cx) + (w[1] + s * ey - cy) * (w[1] + s * ey - cy));
}

/* ---------------------------------------------------------------------------------------------
 * Geometry */
static void test_segments(void)
{
    /* crossing, apart, collinear overlapping, collinear apart, end on the other, T, parallel */
    CHECK(hg_segments_meet(0, 0, 2, 2, 0, 2, 2, 0), "an X crosses");
    CHECK(!hg_segments_meet(0, 0, 1, 0, 0, 1, 1, 1), "parallel segments apart");
    CHECK(hg_segments_meet(0, 0, 2, 0, 1, 0, 3, 0), "collinear overlapping segments meet");
    CHECK(!hg_segments_meet(0, 0, 1, 0, 2, 0, 3, 0), "collinear segments apart do not meet");
    CHECK(hg_segments_meet(0, 0, 2, 0, 2, 0, 2, 5), "segments sharing an end meet");
    CHECK(hg_segments_meet(0, 0, 2, 0, 0, 0, -1, 5) && hg_segments_meet(0, 0, -1, 5, 0, 0, 2, 0),
          "segments sharing a first end meet, either way round");
    CHECK(hg_segments_meet(0, 0, 2, 0, 1, 0, 1, 3), "a T meets");
    CHECK(!hg_segments_meet(0, 0, 2, 0, 1, 1e-9, 1, 3), "a T just short of the bar does not meet");
    CHECK(hg_orient(0, 0, 1, 0, 0, 1) > 0.0 && hg_orient(0, 0, 1, 0, 0, -1) < 0.0, "orientation signs");
}

/* The clearance of a wall in the body frame against 400 samples of the body's outline (so to
 * within half their spacing, 2 mm). */
static void test_wall_margin_against_sampling(void)
{
    int trial, hits = 0;
    for (trial = 0; trial < 400; ++trial) {
        double w[4], ref = INFINITY, m;
        int i;
        w[0] = uniform(-0.7, 0.7);
        w[1] = uniform(-0.7, 0.7);
        w[2] = uniform(-0.7, 0.7);
        w[3] = uniform(-0.7, 0.7);
        m = hg_wall_margin(w[0], w[1], w[2], w[3]);
        for (i = 0; i < 400; ++i) {  /* the outline, 100 points a side */
            const double s = (i % 100) / 100.0;
            const int side = i / 100;
            double px, py;
            if (side == 0) {
                px = X_BACK + s * (X_FRONT - X_BACK);
                py = Y_RIGHT;
            } else if (side == 1) {
                px = X_FRONT;
                py = Y_RIGHT + s * (Y_LEFT - Y_RIGHT);
            } else if (side == 2) {
                px = X_FRONT - s * (X_FRONT - X_BACK);
                py = Y_LEFT;
            } else {
                px = X_BACK;
                py = Y_LEFT - s * (Y_LEFT - Y_RIGHT);
            }
            ref = fmin(ref, distance_to_wall(px, py, w));
        }
        {
            const int inside = (w[0] >= X_BACK && w[0] <= X_FRONT && w[1] >= Y_RIGHT && w[1] <= Y_LEFT)
                               || (w[2] >= X_BACK && w[2] <= X_FRONT && w[3] >= Y_RIGHT && w[3] <= Y_LEFT);
            CHECK(m <= ref + 1e-12, "wall (%g %g %g %g): margin %.9g beyond the sampled distance %.9g", w[0], w[1],
                  w[2], w[3], m, ref);
            if (ref > 3e-3 && !inside) {  /* apart: the Euclidean distance */
                CHECK(m >= ref - 2.5e-3, "wall (%g %g %g %g): margin %.9g, sampled distance %.9g",
                      w[0], w[1], w[2], w[3], m, ref);
            } else if (inside || ref < 1e-3) {  /* touching or cutting the body: not positive */
                CHECK(m <= 1e-3, "wall (%g %g %g %g) meets the body but scores %.9g", w[0], w[1], w[2], w[3], m);
                hits += 1;
            }
        }
    }
    CHECK(hits > 20, "only %d of 400 random walls met the body: the test did not test overlap", hits);
}

/* The grid walk gives the brute-force minimum, and the far-wall shortcut never changes it. */
static void test_body_margin_grid_equals_brute_force(void)
{
    enum { NW = 60, NX = 8, NY = 8 };
    double walls[4 * NW];
    int cell_start[NX * NY + 1], cell_walls[NW * NX * NY];
    int i, trial, n = 0, cell;
    const double cell_size = 0.5, x0 = -1.0, y0 = -1.0;
    hg_env brute = plain_env(walls, NW), grid;
    for (i = 0; i < NW; ++i) {
        const double cx = uniform(-0.8, 2.8), cy = uniform(-0.8, 2.8), a = uniform(0.0, 6.3);
        const double len = uniform(0.05, 0.4);
        walls[4 * i] = cx;
        walls[4 * i + 1] = cy;
        walls[4 * i + 2] = cx + len * cos(a);
        walls[4 * i + 3] = cy + len * sin(a);
    }
    for (cell = 0; cell < NX * NY; ++cell) {  /* every cell a wall's bounding box touches lists it */
        const double lx = x0 + (cell % NX) * cell_size, ly = y0 + (cell / NX) * cell_size;
        cell_start[cell] = n;
        for (i = 0; i < NW; ++i) {
            const double *w = walls + 4 * i;
            if (fmin(w[0], w[2]) <= lx + cell_size && fmax(w[0], w[2]) >= lx && fmin(w[1], w[3]) <= ly + cell_size
                && fmax(w[1], w[3]) >= ly) {
                cell_walls[n++] = i;
            }
        }
    }
    cell_start[NX * NY] = n;
    grid = brute;
    grid.cell_start = cell_start;
    grid.cell_walls = cell_walls;
    grid.grid_nx = NX;
    grid.grid_ny = NY;
    grid.grid_x0 = x0;
    grid.grid_y0 = y0;
    grid.grid_cell = cell_size;
    for (trial = 0; trial < 300; ++trial) {
        const double x[3] = {uniform(-0.5, 2.5), uniform(-0.5, 2.5), uniform(-3.2, 3.2)};
        double ref = brute.clearance_cap;
        const double c = cos(x[2]), s = sin(x[2]);
        const double mb = hg_body_margin(x, &brute), mg = hg_body_margin(x, &grid);
        for (i = 0; i < NW; ++i) {  /* every wall, no shortcut */
            const double *w = walls + 4 * i;
            const double ax = w[0] - x[0], ay = w[1] - x[1], bx = w[2] - x[0], by = w[3] - x[1];
            ref = fmin(ref, hg_wall_margin(c * ax + s * ay, -s * ax + c * ay, c * bx + s * by, -s * bx + c * by));
        }
        CHECK(mb == mg, "pose (%g %g %g): brute force %.17g, grid %.17g", x[0], x[1], x[2], mb, mg);
        CHECK(fabs(mb - ref) <= 1e-12 * (1.0 + fabs(ref)), "pose (%g %g %g): margin %.17g, every wall %.17g",
              x[0], x[1], x[2], mb, ref);
    }
    brute.safety = 0.25;
    {
        const double x[3] = {0.5, 0.5, 0.3};
        brute.cell_start = NULL;
        CHECK(fabs(hg_body_margin(x, &brute) - (hg_body_margin(x, &grid) - 0.25)) <= 1e-15,
              "the safety margin is subtracted");
    }
}

/* A sweep the runtime certifies clear stays clear at every sampled moment of the motion. */
static void test_sweep_is_clear_is_sound(void)
{
    const double walls[8] = {1.0, -1.0, 1.0, 1.0, -1.0, 0.6, 2.0, 0.6};
    hg_env env = plain_env(walls, 2);
    int trial, certified = 0;
    for (trial = 0; trial < 200; ++trial) {
        const double xa[3] = {uniform(-0.5, 0.5), uniform(-0.4, 0.2), uniform(-1.0, 1.0)};
        const double t = uniform(0.0, 0.6);
        double xb[3];
        const double stray = 0.125 * t * t * accel_any(1, xa, PARAMS);
        flow_any(1, xa, t, &env, xb);
        if (hg_body_margin(xa, &env) < 0.0 || hg_body_margin(xb, &env) < 0.0) {
            continue;
        }
        if (hg_sweep_is_clear(xa, xb, stray, &env)) {
            int k;
            certified += 1;
            for (k = 0; k <= 200; ++k) {
                double x[3];
                flow_any(1, xa, t * k / 200.0, &env, x);
                CHECK(hg_body_margin(x, &env) >= 0.0, "certified sweep hits a wall at %g of %g s", t * k / 200.0, t);
            }
        }
    }
    CHECK(certified > 20, "only %d sweeps certified: the test did not test the sweep", certified);
}

/* ---------------------------------------------------------------------------------------------
 * Event location against a fine scan */
static void test_first_violation_against_scan(void)
{
    const double walls[12] = {1.2, -2.0, 1.2, -0.4, -2.0, 1.4, 3.0, 1.4, 0.0, -1.5, 1.0, -1.5};
    hg_env env = plain_env(walls, 3);
    int trial, found = 0;
    for (trial = 0; trial < 120; ++trial) {
        const int mode = trial % 2;
        const double x0[3] = {uniform(-0.6, 0.6), uniform(-0.6, 0.6), uniform(-3.2, 3.2)};
        const double t_cap = uniform(0.2, 4.0);
        double t_hit, m[MAX_MARGINS], x[3];
        int which, status, k, i, nm = N_MARGINS[mode];
        double t_scan = INFINITY;
        const double step = 2e-4;
        margins_any(mode, x0, &env, m);
        if (!(m[0] >= 0.0 && m[1] >= 0.0)) {
            continue;
        }
        status = hg_first_violation(mode, x0, t_cap, 0.0, &env, workspace.intervals, NULL, NULL, &t_hit, &which);
        CHECK(status == HG_OK, "trial %d: status %d", trial, status);
        for (i = 0; i * step <= t_cap; ++i) {  /* the first sampled violation */
            flow_any(mode, x0, i * step, &env, x);
            margins_any(mode, x, &env, m);
            for (k = 0; k < nm; ++k) {
                if (m[k] < 0.0) {
                    t_scan = i * step;
                    break;
                }
            }
            if (t_scan < INFINITY) {
                break;
            }
        }
        /* never past a violation the scan sees; not before it by more than a scan step, unless the
         * scan stepped over a dip */
        if (t_scan < INFINITY) {
            found += 1;
            CHECK(which >= 0 && t_hit <= t_scan, "trial %d: t_hit %.12g (margin %d) after the scan's %.12g",
                  trial, t_hit, which, t_scan);
        } else {
            CHECK(which >= 0 || t_hit == t_cap, "trial %d: no violation, but t_hit %.12g", trial, t_hit);
        }
        if (which >= 0) {  /* the margin holds at t_hit and has failed just after it */
            double after;
            flow_any(mode, x0, t_hit, &env, x);
            margins_any(mode, x, &env, m);
            CHECK(m[which] >= -1e-12, "trial %d: margin %d is %.3g at t_hit", trial, which, m[which]);
            flow_any(mode, x0, fmin(t_hit + 4.0 * TTV_TOL, t_cap), &env, x);
            margins_any(mode, x, &env, m);
            after = m[which];
            CHECK(after <= 1e-8, "trial %d: margin %d is %.3g just after t_hit", trial, which, after);
            CHECK(t_hit >= t_scan - step - 1e-9 || after < 0.0,
                  "trial %d: t_hit %.12g well before the scan's %.12g, and no violation there", trial, t_hit, t_scan);
        }
    }
    CHECK(found > 30, "only %d of 120 dwells met a violation: the test did not test it", found);
    {  /* a violation at the start: t_hit = 0 */
        const double x0[3] = {2.5, 0.0, 0.0};
        double t_hit;
        int which;
        CHECK(hg_first_violation(0, x0, 1.0, 0.0, &env, workspace.intervals, NULL, NULL, &t_hit, &which) == HG_OK && t_hit == 0.0 && which == 1,
              "a state that violates at once: t_hit %g, which %d", t_hit, which);
    }
}

/* ---------------------------------------------------------------------------------------------
 * The search against exhaustive enumeration */
typedef struct {
    double cost;
    int n;
    int modes[MAX_SEGMENTS];
    long complete;
} enumeration;

/* Every restricted trace from q (the successor rule, forced modes, blocking), no bound. */
static void enumerate(const hg_env *env, const hg_search_opts *o, int prev, int forced, const double *x,
                      double elapsed, double cost, int depth, int *modes, enumeration *best)
{
    const double cap = fmin(o->t_max, o->horizon - elapsed);
    const double shortest = fmin(o->t_min, cap);
    int i;
    for (i = 0; SUCCESSORS[prev][i] >= 0; ++i) {
        const int q = SUCCESSORS[prev][i];
        double xr[3], xn[3], t_hit, dwell, total;
        int which, status, next_forced = -1;
        if (forced >= 0 && q != forced) {
            continue;
        }
        transition_any(prev, q, x, env->params, xr);
        if (q == prev) {
            xr[0] = x[0];
            xr[1] = x[1];
            xr[2] = x[2];
        }
        status = hg_time_to_violation(q, xr, cap, env, &t_hit, &which);
        if (status < 0 || (which >= 0 && t_hit < shortest - DWELL_EPS)) {
            continue;  /* blocked */
        }
        dwell = (which >= 0) ? t_hit : cap;
        if (which >= 0 && status == HG_OK) {
            next_forced = FORCED[q][which];
        }
        total = cost + segment_cost_any(q, xr, dwell, env);
        modes[depth] = q;
        if (elapsed + dwell >= o->horizon - DWELL_EPS) {
            flow_any(q, xr, dwell, env, xn);
            total += terminal_cost(xn, env);
            best->complete += 1;
            if (best->n == 0 || total < best->cost) {
                int k;
                best->cost = total;
                best->n = depth + 1;
                for (k = 0; k <= depth; ++k) {
                    best->modes[k] = modes[k];
                }
            }
        } else if (depth + 1 < MAX_SEGMENTS) {
            flow_any(q, xr, dwell, env, xn);
            enumerate(env, o, q, next_forced, xn, elapsed + dwell, total, depth + 1, modes, best);
        }
    }
}

static void test_search_against_enumeration(void)
{
    const double walls[8] = {1.7, -1.0, 1.7, 2.5, -1.0, 1.6, 1.0, 1.6};
    hg_env env = plain_env(walls, 2);
    int trial;
    for (trial = 0; trial < 40; ++trial) {
        const double x0[3] = {uniform(-0.5, 0.8), uniform(-0.5, 0.8), uniform(-3.0, 3.0)};
        hg_search_opts o = {0.0, 0.0, 0.0, 0, 0, 0, 0.0, NULL};
        hg_trace bounded, full;
        enumeration ref;
        int modes[MAX_SEGMENTS], sb, sf, k, mode = trial % N_MODES;
        o.horizon = 1.5;
        o.t_min = 0.4;
        o.t_max = 0.8;
        o.max_nodes = 1000000;
        o.bound = 1;  /* the running cost only: the same least cost as with the cost to come */
        ref.n = 0;
        ref.cost = INFINITY;
        ref.complete = 0;
        sb = hg_search(mode, -1, x0, &env, &o, &workspace, &bounded);
        {
            const double cost_1 = bounded.cost;
            const long nodes_1 = bounded.nodes;
            o.bound = 2;
            sb = hg_search(mode, -1, x0, &env, &o, &workspace, &bounded);
            CHECK(bounded.n_segments == 0 || fabs(bounded.cost - cost_1) <= 1e-12 * cost_1,
                  "trial %d: the cost-to-come bound changed the cost: %.17g vs %.17g", trial, bounded.cost, cost_1);
            CHECK(bounded.nodes <= nodes_1, "trial %d: the cost-to-come bound visited more nodes (%ld > %ld)", trial,
                  bounded.nodes, nodes_1);
        }
        o.bound = 0;
        sf = hg_search(mode, -1, x0, &env, &o, &workspace, &full);
        enumerate(&env, &o, mode, -1, x0, 0.0, 0.0, 0, modes, &ref);
        CHECK(sb == HG_OK && sf == HG_OK, "trial %d: statuses %d %d", trial, sb, sf);
        CHECK(full.explored == ref.complete, "trial %d: %ld traces explored, %ld by enumeration", trial,
              full.explored, ref.complete);
        CHECK(full.n_segments == ref.n && bounded.n_segments == ref.n, "trial %d: %d and %d segments, %d enumerated",
              trial, full.n_segments, bounded.n_segments, ref.n);
        if (ref.n > 0) {
            CHECK(fabs(full.cost - ref.cost) <= 1e-12 * ref.cost && fabs(bounded.cost - ref.cost) <= 1e-12 * ref.cost,
                  "trial %d: costs %.17g (all) %.17g (bound), enumerated %.17g", trial, full.cost, bounded.cost,
                  ref.cost);
            for (k = 0; k < ref.n && k < full.n_segments; ++k) {
                CHECK(full.modes[k] == ref.modes[k], "trial %d: segment %d is mode %d, enumerated %d", trial, k,
                      full.modes[k], ref.modes[k]);
            }
            CHECK(bounded.nodes <= full.nodes, "trial %d: the bound visited more nodes (%ld > %ld)", trial,
                  bounded.nodes, full.nodes);
        }
    }
    {  /* the budget: TRUNCATED, with the best trace found so far */
        const double x0[3] = {0.0, 0.0, 0.0};
        hg_search_opts o = {0.0, 0.0, 0.0, 0, 0, 0, 0.0, NULL};
        hg_trace t;
        o.horizon = 1.5;
        o.t_min = 0.4;
        o.t_max = 0.8;
        o.max_nodes = 3;
        o.bound = 0;
        CHECK(hg_search(0, -1, x0, &env, &o, &workspace, &t) == HG_TRUNCATED && t.nodes == 3, "a budget of 3 nodes: %ld", t.nodes);
        o.horizon = o.t_min * (MAX_HORIZON_DWELLS + 1);
        CHECK(hg_search(0, -1, x0, &env, &o, &workspace, &t) == HG_ERR_ARG, "a horizon of more than MAX_HORIZON_DWELLS dwells");
    }
}

/* A clock that advances 1 ms at every reading: the deadline is then a count of readings. */
static double fake_now = 0.0;
static double fake_clock(void)
{
    fake_now += 1e-3;
    return fake_now;
}

/* Budgeted calls: a search resumed call after call (a few evaluations each, or a deadline) ends
 * with the one-shot search's trace; a hint decides only between ties; the workspace holds the
 * whole state (a second workspace in between does not disturb it). */
static void test_search_in_slices(void)
{
    const double walls[8] = {1.7, -1.0, 1.7, 2.5, -1.0, 1.6, 1.0, 1.6};
    hg_env env = plain_env(walls, 2);
    static hg_workspace other;
    int trial;
    for (trial = 0; trial < 30; ++trial) {
        const double x0[3] = {uniform(-0.5, 0.8), uniform(-0.5, 0.8), uniform(-3.0, 3.0)};
        hg_search_opts o = {1.5, 0.4, 0.8, 1000000, 1, 0, 0.0, NULL};
        hg_trace whole, sliced, hinted;
        int mode = trial % N_MODES, calls = 0, status, k, hint[MAX_SEGMENTS];
        CHECK(hg_search(mode, -1, x0, &env, &o, &other, &whole) == HG_OK, "trial %d: the one-shot search", trial);
        o.max_evals = 1 + trial % 7;
        if (trial % 2) {  /* or a deadline of 3 clock readings */
            o.max_evals = 0;
            o.clock = fake_clock;
            o.deadline = 2.5e-3;
        }
        CHECK(hg_search_begin(&workspace, mode, -1, x0, &env, &o, NULL, 0) == HG_OK, "trial %d: begin", trial);
        do {
            status = hg_search_resume(&workspace, &env, &o, &sliced);
            ++calls;
            if (calls == 2) {  /* another search in between, in its own workspace */
                hg_search_opts plain = {1.5, 0.4, 0.8, 1000000, 1, 0, 0.0, NULL};
                hg_trace t;
                hg_search((mode + 1) % N_MODES, -1, x0, &env, &plain, &other, &t);
            }
        } while (status == HG_PENDING && calls < 100000);
        CHECK(status == HG_OK && calls > 1, "trial %d: %d calls end in status %d", trial, calls, status);
        CHECK(sliced.n_segments == whole.n_segments && sliced.cost == whole.cost && sliced.nodes == whole.nodes,
              "trial %d: in slices %d segments, cost %.17g, %ld nodes; at once %d, %.17g, %ld", trial,
              sliced.n_segments, sliced.cost, sliced.nodes, whole.n_segments, whole.cost, whole.nodes);
        for (k = 0; k < whole.n_segments && k < sliced.n_segments; ++k) {
            CHECK(sliced.modes[k] == whole.modes[k] && sliced.dwells[k] == whole.dwells[k],
                  "trial %d: segment %d differs", trial, k);
        }
        for (k = 0; k < MAX_SEGMENTS; ++k) {  /* any hint: the same least cost */
            hint[k] = (k * 7 + trial) % N_MODES;
        }
        o.max_evals = 0;
        o.clock = NULL;
        o.deadline = 0.0;
        CHECK(hg_search_begin(&workspace, mode, -1, x0, &env, &o, hint, MAX_SEGMENTS) == HG_OK
                  && hg_search_resume(&workspace, &env, &o, &hinted) == HG_OK, "trial %d: hinted search", trial);
        CHECK(hinted.n_segments > 0 ? fabs(hinted.cost - whole.cost) <= 1e-12 * whole.cost : whole.n_segments == 0,
              "trial %d: a hint changed the cost: %.17g vs %.17g", trial, hinted.cost, whole.cost);
        if (whole.n_segments > 0) {  /* the best trace as the hint: found first, never more nodes */
            CHECK(hg_search_begin(&workspace, mode, -1, x0, &env, &o, whole.modes, whole.n_segments) == HG_OK
                      && hg_search_resume(&workspace, &env, &o, &hinted) == HG_OK, "trial %d: hinted", trial);
            CHECK(hinted.cost == whole.cost && hinted.nodes <= whole.nodes,
                  "trial %d: hinted by the answer: cost %.17g (%.17g), %ld nodes (%ld)", trial, hinted.cost,
                  whole.cost, hinted.nodes, whole.nodes);
        }
    }
    {  /* a budget too small for any complete trace: PENDING with no trace; bad budgets refused */
        const double x0[3] = {0.0, 0.0, 0.0};
        hg_search_opts o = {1.5, 0.4, 0.8, 1000000, 1, 1, 0.0, NULL};
        hg_trace t;
        CHECK(hg_search_begin(&workspace, 0, -1, x0, &env, &o, NULL, 0) == HG_OK
                  && hg_search_resume(&workspace, &env, &o, &t) == HG_PENDING && t.n_segments == 0,
              "one evaluation: PENDING and no trace (%d segments)", t.n_segments);
        CHECK(hg_search(0, -1, x0, &env, &o, &workspace, &t) == HG_TRUNCATED, "one-shot with one evaluation");
        o.max_evals = -1;
        CHECK(hg_search(0, -1, x0, &env, &o, &workspace, &t) == HG_ERR_ARG, "a negative evaluation budget");
        o.max_evals = 0;
        o.deadline = NAN;
        CHECK(hg_search(0, -1, x0, &env, &o, &workspace, &t) == HG_ERR_ARG, "a NaN deadline");
        o.deadline = 0.0;
        CHECK(hg_search_begin(&workspace, 0, -1, x0, &env, &o, NULL, 2) == HG_ERR_NULL, "a NULL hint of 2 modes");
    }
}

/* The controller step on the mock model: a full step commands the search's first segment, then
 * with one evaluation per step it follows the rest of that trace (FALLBACK) and, when that is used
 * up, the safe mode (stop); every commanded pose stays clear of the walls (dense sampling). */
static void test_controller_fallback(void)
{
    const double walls[8] = {1.7, -1.0, 1.7, 2.5, -1.0, 1.6, 1.0, 1.6};
    hg_env env = plain_env(walls, 2);
    hg_controller_opts co = {{1.5, 0.4, 0.8, 1000000, 1, 0, 0.0, NULL}, 0.0, 2};
    hg_controller c;
    hg_command cmd;
    double x[3] = {0.0, 0.0, 0.3}, now = 0.0, xn[3];
    int step, fallbacks = 0, safe = 0, k;
    CHECK(hg_controller_init(&c, &env, &co, &workspace) == HG_OK, "controller_init");
    CHECK(hg_controller_step(&c, now, 0, x, &cmd) == HG_OK && cmd.status == HG_CMD_DECIDED && !cmd.truncated
              && cmd.trace.n_segments > 1, "a full step decides (%d, %d segments)", cmd.status, cmd.trace.n_segments);
    co.search.max_evals = 1;
    for (step = 0; step < 10; ++step) {
        const int mode = cmd.to_mode;
        for (k = 1; k <= 50; ++k) {  /* the commanded dwell, sampled */
            double m[MAX_MARGINS];
            flow_any(mode, x, cmd.dwell * k / 50.0, &env, xn);
            margins_any(mode, xn, &env, m);
            CHECK(m[0] >= 0.0, "step %d: the body crosses a wall at %.3f s of its dwell", step, cmd.dwell * k / 50.0);
        }
        flow_any(mode, x, cmd.dwell, &env, xn);
        x[0] = xn[0];
        x[1] = xn[1];
        x[2] = xn[2];
        now += cmd.dwell;
        CHECK(hg_controller_step(&c, now, mode, x, &cmd) == HG_OK, "step %d", step);
        CHECK(cmd.truncated, "step %d: one evaluation cannot finish a search", step);
        fallbacks += cmd.status == HG_CMD_FALLBACK;
        safe += cmd.status == HG_CMD_SAFE;
        CHECK(cmd.status != HG_CMD_SAFE || (cmd.to_mode == 2 && safe == step + 1 - fallbacks),
              "step %d: the safe mode comes last", step);
    }
    CHECK(fallbacks > 0 && safe > 0, "%d fallbacks, %d safe stops", fallbacks, safe);
    CHECK(c.steps == 11 && c.fallbacks == fallbacks && c.safe_stops == safe && c.truncated == 10, "the counters");
    CHECK(hg_controller_forced(&c, now, 2) == -1, "nothing forced after a safe stop");
}

/* ---------------------------------------------------------------------------------------------
 * RK4, the field and the argument checks */
static void test_rk4_field_and_checks(void)
{
    const double field[9] = {0.0, 1.0, 2.0, 1.0, 2.0, 3.0, 2.0, 3.0, 4.0};  /* f(i, j) = i + j */
    hg_env env = plain_env(NULL, 0);
    const double x0[3] = {0.1, -0.2, 0.7};
    double x_rk4[3], x_exact[3], J;
    flow_any(0, x0, 1.3, &env, x_exact);
    hg_integrate_rk4(rhs_straight, x0, 1.3, &env, x_rk4, &J);
    CHECK(fabs(x_rk4[0] - x_exact[0]) < 1e-12 && fabs(x_rk4[1] - x_exact[1]) < 1e-12, "RK4 on a straight line");
    CHECK(fabs(J - segment_cost_any(0, x0, 1.3, &env)) < 1e-9, "RK4 cost %.12g, quadrature %.12g", J,
          segment_cost_any(0, x0, 1.3, &env));
    CHECK(hg_field_value(&env, 0.3, 0.4, 0.0) == 0.0, "no field: 0");
    env.field = field;
    env.field_nx = env.field_ny = 3;
    env.field_x0 = env.field_y0 = 0.0;
    env.field_h = 0.5;
    CHECK(fabs(hg_field_value(&env, 0.3, 0.4, 0.0) - (0.6 + 0.8)) < 1e-15, "the field is bilinear: %.17g",
          hg_field_value(&env, 0.3, 0.4, 0.0));
    CHECK(hg_field_value(&env, -5.0, 9.0, 0.0) == 2.0, "the field is clamped to its grid");
    {   /* four heading layers, constant k*k on layer k: linear between layers, round the turn */
        double layers[36];
        int k, n;
        for (k = 0; k < 4; k++) {
            for (n = 0; n < 9; n++) {
                layers[9 * k + n] = (double)(k * k);
            }
        }
        env.field = layers;
        env.field_nk = 4;
        CHECK(fabs(hg_field_value(&env, 0.3, 0.4, 2.0 * HG_PI * 1.5 / 4.0) - 2.5) < 1e-12, "between layers 1 and 2");
        CHECK(fabs(hg_field_value(&env, 0.3, 0.4, 2.0 * HG_PI * 3.5 / 4.0) - 4.5) < 1e-12, "between layers 3 and 0");
        CHECK(fabs(hg_field_value(&env, 0.3, 0.4, -2.0 * HG_PI * 0.25 / 4.0) - 2.25) < 1e-12,
              "a negative heading: %.17g", hg_field_value(&env, 0.3, 0.4, -2.0 * HG_PI * 0.25 / 4.0));
        CHECK(fabs(hg_field_value(&env, 0.3, 0.4, 2.0 * HG_PI * 6.0) - 0.0) < 1e-9, "six turns: layer 0");
        env.field = field;
        env.field_nk = 1;
    }
    {
        const double nan_state[3] = {0.0, NAN, 0.0};
        double x[3];
        CHECK(hg_flow(3, x0, 1.0, &env, x) == HG_ERR_MODE, "mode out of range");
        CHECK(hg_flow(0, nan_state, 1.0, &env, x) == HG_ERR_NONFINITE, "a NaN state");
        CHECK(hg_flow(0, x0, -1.0, &env, x) == HG_ERR_ARG, "a negative time");
        CHECK(hg_flow(0, x0, T_LIMIT * 2.0, &env, x) == HG_ERR_ARG, "a time beyond T_LIMIT");
        CHECK(hg_flow(0, x0, 1.0, NULL, x) == HG_ERR_NULL, "no env");
        env.clearance_cap = 0.0;
        CHECK(hg_flow(0, x0, 1.0, &env, x) == HG_ERR_ARG, "a clearance cap of 0");
    }
}

/* The batched and checked forms of the public API agree with the kernels they wrap. */
static void test_api_forms(void)
{
    hg_env env = plain_env(NULL, 0);
    const double x0[6] = {0.0, 0.0, 0.0, 0.5, 0.5, 1.0}, t[2] = {0.5, 1.0}, caps[2] = {5.0, 5.0};
    double x[6], m[2 * MAX_MARGINS], J[2], t_hit[2], one[3], j1, xo[3];
    int which[2], k;
    CHECK(hg_n_margins(2) == 1 && hg_n_margins(-1) == HG_ERR_MODE, "n_margins");
    CHECK(hg_flow_batch(1, 2, x0, t, &env, x) == HG_OK, "flow_batch");
    flow_any(1, x0 + 3, 1.0, &env, one);
    CHECK(x[3] == one[0] && x[4] == one[1] && x[5] == one[2], "flow_batch row 2");
    CHECK(hg_margins_batch(0, 2, x0, &env, m) == HG_OK && m[1] == X_WALL && m[3] == X_WALL - 0.5, "margins_batch");
    CHECK(hg_margins(0, x0, &env, m) == HG_OK && m[0] == env.clearance_cap, "margins: no walls, the cap");
    CHECK(hg_segment_cost_batch(0, 2, x0, t, &env, J) == HG_OK, "segment_cost_batch");
    CHECK(hg_segment_cost(0, x0 + 3, 1.0, &env, &j1) == HG_OK && j1 == J[1], "segment_cost row 2");
    CHECK(hg_time_to_violation_batch(0, 2, x0, caps, &env, t_hit, which) == HG_OK, "time_to_violation_batch");
    for (k = 0; k < 2; ++k) {  /* straight along x from x0 at 0.8 m/s: x reaches X_WALL */
        CHECK(which[k] == 1 && fabs(t_hit[k] - (X_WALL - x0[3 * k]) / (PARAMS[0] * cos(x0[3 * k + 2]))) < 1e-9,
              "row %d: t_hit %.12g", k, t_hit[k]);
    }
    CHECK(hg_transition(2, 0, x0, &env, xo) == 1 && xo[2] == 0.7853981633974483, "transition with an action");
    CHECK(hg_transition(0, 0, x0 + 3, &env, xo) == 1 && xo[2] == 1.0, "the self transition");
    CHECK(hg_terminal(x0 + 3, &env, &j1) == HG_OK && j1 == 0.5 * (0.25 + 0.25), "terminal cost %.17g", j1);
    CHECK(hg_terminal(x0, &env, NULL) == HG_ERR_NULL && hg_terminal(x0, NULL, &j1) == HG_ERR_NULL,
          "terminal cost: NULL result, no env");
    CHECK(hg_flow_batch(0, -1, x0, t, &env, x) == HG_ERR_ARG && hg_flow_batch(0, 1, NULL, t, &env, x) == HG_ERR_NULL,
          "flow_batch: bad count, NULL rows");
}

int main(void)
{
    test_api_forms();
    test_segments();
    test_wall_margin_against_sampling();
    test_body_margin_grid_equals_brute_force();
    test_sweep_is_clear_is_sound();
    test_first_violation_against_scan();
    test_search_against_enumeration();
    test_search_in_slices();
    test_controller_fallback();
    test_rk4_field_and_checks();
    printf("runtime: %ld passed, %ld failed\n", n_pass, n_fail);
    return n_fail > 0;
}
