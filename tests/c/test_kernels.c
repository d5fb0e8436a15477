/* test_kernels.c: memory-safety and argument-checking suite for the C kernels hybridgen emits.
 *
 * One source for every model: compile it together with generated/<name>/<name>.c, e.g.
 *
 *     gcc -std=c99 -g -O1 -fsanitize=address,undefined -fno-sanitize-recover=all \
 *         -fsanitize=float-cast-overflow -DMODEL=tracked_car -DMODEL_UPPER=TRACKED_CAR -Igenerated/tracked_car \
 *         tests/c/test_kernels.c generated/tracked_car/tracked_car.c -o test_kernels -lm
 *
 * (`make sanitize` does this for every example model.) MODEL is the model's name, MODEL_UPPER the
 * prefix of its macros; MODEL_HEADER defaults to "<MODEL>.h".
 *
 * Every public function is called with valid arguments (random states, walls with and without the
 * uniform grid, times) and with hostile ones (NULL pointers, bad counts, non-finite numbers, bad
 * modes, bad search options, a bad grid, huge poses and dwells); each call must return its
 * documented code. For the models with the body of geometry_cases.h, the degenerate_* groups check
 * margins and swept-hull certification of degenerate walls against Shapely's answers there.
 * Inputs and outputs live in heap blocks of exactly the documented size, so AddressSanitizer
 * reports any read or write past them. Each group of checks runs in a child process with a
 * watchdog, so a crash or an endless loop fails that group instead of the whole suite.
 *
 * Usage: test_kernels [-v] [-s SEED] [-w SECONDS] [GROUP ...]   (no GROUP: all; -l lists them)
 * Prints one line per failed check and ends with "N passed, M failed"; exit status 1 on failure.
 */
#define _POSIX_C_SOURCE 200809L

#include <float.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#if !defined(MODEL) || !defined(MODEL_UPPER)
#error "compile with -DMODEL=<name> -DMODEL_UPPER=<NAME> (see the top of this file)"
#endif

#define HG_STR_(x) #x
#define HG_STR(x) HG_STR_(x)
#define HG_CAT_(a, b) a##b
#define HG_CAT(a, b) HG_CAT_(a, b)
#ifndef MODEL_HEADER
#define MODEL_HEADER HG_STR(MODEL.h)
#endif
#include MODEL_HEADER
#include "geometry_cases.h"

/* The model prefix pasted onto a name: F(_flow) is <name>_flow, K(_OK) is <NAME>_OK. */
#define F(suffix) HG_CAT(MODEL, suffix)
#define K(suffix) HG_CAT(MODEL_UPPER, suffix)

typedef F(_env) env_t;
typedef F(_search_opts) opts_t;
typedef F(_trace) trace_t;
typedef F(_workspace) ws_t;
typedef F(_controller) ctrl_t;
typedef F(_controller_opts) ctrl_opts_t;
typedef F(_command) cmd_t;

static ws_t the_ws;  /* the searches' workspace (static: it is large) */

#define NS K(_N_STATES)
#define NP K(_N_PARAMS)
#define NM K(_N_MODES)
#define MM K(_MAX_MARGINS)
#define MSEG K(_MAX_SEGMENTS)
#define OK K(_OK)
#define UNRESOLVED K(_UNRESOLVED)
#define TRUNCATED K(_TRUNCATED)
#define E_MODE K(_ERR_MODE)
#define E_NULL K(_ERR_NULL)
#define E_NONFINITE K(_ERR_NONFINITE)
#define E_ARG K(_ERR_ARG)

static const char *model_name = HG_STR(MODEL);

/* ---------------------------------------------------------------------------------------------
 * Checks and bookkeeping */
static long n_pass, n_fail;
static int verbose;
static const char *group = "";

static void check_at(int ok, int line, const char *fmt, ...)
{
    if (ok) {
        n_pass++;
        return;
    }
    n_fail++;
    if (n_fail <= 40) {
        va_list ap;
        fprintf(stdout, "FAIL %s [%s] test_kernels.c:%d: ", model_name, group, line);
        va_start(ap, fmt);
        vfprintf(stdout, fmt, ap);
        va_end(ap);
        fputc('\n', stdout);
        fflush(stdout);
    } else if (n_fail == 41) {
        fprintf(stdout, "FAIL %s [%s] ... further failures of this group not shown\n", model_name, group);
    }
}
#define CHECK(cond, ...) check_at((cond) ? 1 : 0, __LINE__, __VA_ARGS__)

static const char *rc_name(int rc)
{
    if (rc == OK) return "OK";
    if (rc == UNRESOLVED) return "UNRESOLVED (or: transition enabled)";
    if (rc == TRUNCATED) return "TRUNCATED";
    if (rc == E_MODE) return "ERR_MODE";
    if (rc == E_NULL) return "ERR_NULL";
    if (rc == E_NONFINITE) return "ERR_NONFINITE";
    if (rc == E_ARG) return "ERR_ARG";
    return "(undocumented code)";
}

/* rc must equal want; `what` says which call it was. */
#define EXPECT(rc, want, ...) expect_at((rc), (want), -999, __LINE__, __VA_ARGS__)
/* rc must equal want or want2 (where the header leaves the exact code open). */
#define EXPECT2(rc, want, want2, ...) expect_at((rc), (want), (want2), __LINE__, __VA_ARGS__)

static void expect_at(int rc, int want, int want2, int line, const char *fmt, ...)
{
    char what[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    if (want2 == -999) {
        check_at(rc == want, line, "%s returned %d %s, expected %s", what, rc, rc_name(rc), rc_name(want));
    } else {
        check_at(rc == want || rc == want2, line, "%s returned %d %s, expected %s or %s", what, rc,
                 rc_name(rc), rc_name(want), rc_name(want2));
    }
}

/* ---------------------------------------------------------------------------------------------
 * Exact-size heap blocks (AddressSanitizer catches any access past them) and random numbers */
static void *xmalloc(size_t n)
{
    void *p = malloc(n > 0 ? n : 1);
    if (p == NULL) {
        fprintf(stdout, "out of memory\n");
        exit(2);
    }
    return p;
}

/* n doubles; with n = 0 a block of no usable size (every access is reported). */
static double *dalloc(size_t n)
{
    double *p = (double *)malloc(n * sizeof(double));
    if (p == NULL) {
        p = (double *)xmalloc(1);  /* malloc(0) may return NULL; a one-byte block is still too small */
    }
    return p;
}

static int *ialloc(size_t n)
{
    int *p = (int *)malloc(n * sizeof(int));
    if (p == NULL) {
        p = (int *)xmalloc(1);
    }
    return p;
}

static unsigned long long rng_state = 0x9e3779b97f4a7c15ULL;

static double urand(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) * (1.0 / 9007199254740992.0);
}

static double uniform(double lo, double hi)
{
    return lo + (hi - lo) * urand();
}

/* A valid state: every component in [0.1, 1.9] (positive levels for the tanks, poses and
 * curvatures inside the cars' invariants). */
static double *random_state(void)
{
    double *x = dalloc(NS);
    int i;
    for (i = 0; i < NS; ++i) {
        x[i] = uniform(0.1, 1.9);
    }
    return x;
}

static int same(double a, double b)
{
    return (a == b) || (isnan(a) && isnan(b));
}

static int close_to(double a, double b, double tol)
{
    return same(a, b) || fabs(a - b) <= tol * (1.0 + fabs(a) + fabs(b));
}

/* ---------------------------------------------------------------------------------------------
 * Environments: parameters, walls and the optional uniform grid, each in its own exact block */
typedef struct {
    env_t env;
    double *params;
    double *walls;
    int *cell_start;
    int *cell_walls;
} world;

static double *default_params(void)
{
    double *p = dalloc(NP);
    int i;
    for (i = 0; i < NP; ++i) {
        p[i] = 0.5 + 0.1 * i;  /* goals, tank constants and targets of the examples are all fine */
    }
    return p;
}

/* Bucket the walls into square cells (every cell a wall's bounding box touches lists it), as
 * hybridgen.kernels._grid does. */
static void build_grid(world *w, double cell)
{
    const int n = w->env.n_walls;
    double lox = INFINITY, loy = INFINITY, hix = -INFINITY, hiy = -INFINITY;
    int nx, ny, i, ix, iy, total = 0;
    int *count;
    for (i = 0; i < n; ++i) {
        const double *s = w->walls + 4 * i;
        lox = fmin(lox, fmin(s[0], s[2]));
        hix = fmax(hix, fmax(s[0], s[2]));
        loy = fmin(loy, fmin(s[1], s[3]));
        hiy = fmax(hiy, fmax(s[1], s[3]));
    }
    nx = (int)floor((hix - lox) / cell) + 1;
    ny = (int)floor((hiy - loy) / cell) + 1;
    count = ialloc((size_t)nx * ny);
    memset(count, 0, sizeof(int) * (size_t)nx * ny);
    for (i = 0; i < n; ++i) {
        const double *s = w->walls + 4 * i;
        const int ix0 = (int)floor((fmin(s[0], s[2]) - lox) / cell), ix1 = (int)floor((fmax(s[0], s[2]) - lox) / cell);
        const int iy0 = (int)floor((fmin(s[1], s[3]) - loy) / cell), iy1 = (int)floor((fmax(s[1], s[3]) - loy) / cell);
        for (iy = iy0; iy <= iy1 && iy < ny; ++iy) {
            for (ix = ix0; ix <= ix1 && ix < nx; ++ix) {
                count[iy * nx + ix]++;
                total++;
            }
        }
    }
    w->cell_start = ialloc((size_t)nx * ny + 1);
    w->cell_walls = ialloc((size_t)total);
    w->cell_start[0] = 0;
    for (i = 0; i < nx * ny; ++i) {
        w->cell_start[i + 1] = w->cell_start[i] + count[i];
        count[i] = w->cell_start[i];  /* now the next free slot of the cell */
    }
    for (i = 0; i < n; ++i) {
        const double *s = w->walls + 4 * i;
        const int ix0 = (int)floor((fmin(s[0], s[2]) - lox) / cell), ix1 = (int)floor((fmax(s[0], s[2]) - lox) / cell);
        const int iy0 = (int)floor((fmin(s[1], s[3]) - loy) / cell), iy1 = (int)floor((fmax(s[1], s[3]) - loy) / cell);
        for (iy = iy0; iy <= iy1 && iy < ny; ++iy) {
            for (ix = ix0; ix <= ix1 && ix < nx; ++ix) {
                w->cell_walls[count[iy * nx + ix]++] = i;
            }
        }
    }
    free(count);
    w->env.cell_start = w->cell_start;
    w->env.cell_walls = w->cell_walls;
    w->env.grid_nx = nx;
    w->env.grid_ny = ny;
    w->env.grid_x0 = lox;
    w->env.grid_y0 = loy;
    w->env.grid_cell = cell;
}

/* n_walls random walls around the states' range ([0.1, 1.9]^2), some of them touching it;
 * with_grid also builds the grid. n_walls = 0 leaves walls NULL. */
static world make_world(int n_walls, int with_grid)
{
    world w;
    int i;
    memset(&w, 0, sizeof w);
    w.params = default_params();
    w.env.params = w.params;
    w.env.safety = 0.05;
    w.env.clearance_cap = 2.0;
    w.env.n_walls = n_walls;
    if (n_walls > 0) {
        w.walls = dalloc(4 * (size_t)n_walls);
        for (i = 0; i < n_walls; ++i) {
            const double cx = uniform(-4.0, 6.0), cy = uniform(-4.0, 6.0);
            const double a = uniform(0.0, 6.283185307179586), len = uniform(0.05, 2.0);
            w.walls[4 * i + 0] = cx;
            w.walls[4 * i + 1] = cy;
            w.walls[4 * i + 2] = cx + len * cos(a);
            w.walls[4 * i + 3] = cy + len * sin(a);
        }
        if (i > 0) {  /* one axis-aligned wall crossing the middle of the state range */
            w.walls[0] = 0.0;
            w.walls[1] = 1.0;
            w.walls[2] = 2.0;
            w.walls[3] = 1.0;
        }
        w.env.walls = w.walls;
    }
    if (with_grid && n_walls > 0) {
        build_grid(&w, 0.5);
    }
    return w;
}

static void free_world(world *w)
{
    free(w->params);
    free(w->walls);
    free(w->cell_start);
    free(w->cell_walls);
    memset(w, 0, sizeof *w);
}

/* A second world with the same walls and parameters, bucketed into the grid. */
static world grid_twin(const world *w, double cell)
{
    world g = *w;
    g.params = default_params();
    memcpy(g.params, w->params, sizeof(double) * NP);
    g.env.params = g.params;
    g.walls = dalloc(4 * (size_t)w->env.n_walls);
    memcpy(g.walls, w->walls, sizeof(double) * 4 * (size_t)w->env.n_walls);
    g.env.walls = g.walls;
    g.cell_start = NULL;
    g.cell_walls = NULL;
    build_grid(&g, cell);
    return g;
}

/* mask[k] = 1 for the margins of mode q that see the walls (they differ with and without wall 0
 * through the pose (1, 1)): the no_collision margins of a model with a body, none otherwise. */
static void wall_margin_mask(int q, int *mask)
{
    world none = make_world(0, 0), some = make_world(4, 0);
    double *x = dalloc(NS), m0[MM > 0 ? MM : 1], m1[MM > 0 ? MM : 1];
    int k;
    for (k = 0; k < NS; ++k) x[k] = 1.0;
    for (k = 0; k < MM; ++k) mask[k] = 0;
    if (F(_margins)(q, x, &none.env, m0) == OK && F(_margins)(q, x, &some.env, m1) == OK) {
        for (k = 0; k < F(_n_margins)(q); ++k) mask[k] = !same(m0[k], m1[k]);
    }
    free(x);
    free_world(&none);
    free_world(&some);
}

static opts_t default_opts(void)
{
    opts_t o;
    memset(&o, 0, sizeof o);
    o.horizon = 0.6;
    o.t_min = 0.2;
    o.t_max = 0.4;
    o.max_nodes = 400;
    o.bound = 2;
    return o;
}

/* ---------------------------------------------------------------------------------------------
 * Every public function behind one signature, with valid exact-size outputs, so the hostile
 * groups can sweep them all. The batch forms get 3 rows that repeat (x, t). */
enum {
    FN_FLOW, FN_MARGINS, FN_TTV, FN_COST, FN_TRANSITION, FN_SEARCH,
    FN_FLOW_BATCH, FN_MARGINS_BATCH, FN_TTV_BATCH, FN_COST_BATCH, FN_COUNT
};
static const char *const FN_NAME[FN_COUNT] = {
    "flow", "margins", "time_to_violation", "segment_cost", "transition", "search",
    "flow_batch", "margins_batch", "time_to_violation_batch", "segment_cost_batch"
};
/* functions that take a time argument */
static int fn_has_time(int fn)
{
    return fn == FN_FLOW || fn == FN_TTV || fn == FN_COST || fn == FN_FLOW_BATCH || fn == FN_TTV_BATCH
        || fn == FN_COST_BATCH;
}

#define BATCH_ROWS 3

static int call_fn(int fn, int mode, const double *x, double t, const env_t *env)
{
    int rc = -999, i, which = 0;
    double J = 0.0, t_hit = 0.0;
    if (fn == FN_FLOW) {
        double *out = dalloc(NS);
        rc = F(_flow)(mode, x, t, env, out);
        free(out);
    } else if (fn == FN_MARGINS) {
        const int nmar = F(_n_margins)(mode);
        double *m = dalloc(nmar > 0 ? (size_t)nmar : 0);
        rc = F(_margins)(mode, x, env, m);
        free(m);
    } else if (fn == FN_TTV) {
        rc = F(_time_to_violation)(mode, x, t, env, &t_hit, &which);
    } else if (fn == FN_COST) {
        rc = F(_segment_cost)(mode, x, t, env, &J);
    } else if (fn == FN_TRANSITION) {
        double *out = dalloc(NS);
        rc = F(_transition)(mode, mode, x, env, out);
        free(out);
    } else if (fn == FN_SEARCH) {
        const opts_t o = default_opts();
        trace_t *best = (trace_t *)xmalloc(sizeof(trace_t));
        rc = F(_search)(mode, -1, x, env, &o, &the_ws, best);
        free(best);
    } else {
        /* batch: x may be NULL (then all rows are NULL pointers too: the kernels must say so) */
        double *xs = NULL, *ts = dalloc(BATCH_ROWS);
        for (i = 0; i < BATCH_ROWS; ++i) {
            ts[i] = t;
        }
        if (x != NULL) {
            xs = dalloc((size_t)BATCH_ROWS * NS);
            for (i = 0; i < BATCH_ROWS * NS; ++i) {
                xs[i] = x[i % NS];
            }
        }
        if (fn == FN_FLOW_BATCH) {
            double *out = dalloc((size_t)BATCH_ROWS * NS);
            rc = F(_flow_batch)(mode, BATCH_ROWS, xs, ts, env, out);
            free(out);
        } else if (fn == FN_MARGINS_BATCH) {
            double *out = dalloc((size_t)BATCH_ROWS * MM);
            rc = F(_margins_batch)(mode, BATCH_ROWS, xs, env, out);
            free(out);
        } else if (fn == FN_TTV_BATCH) {
            double *th = dalloc(BATCH_ROWS);
            int *wh = ialloc(BATCH_ROWS);
            rc = F(_time_to_violation_batch)(mode, BATCH_ROWS, xs, ts, env, th, wh);
            free(th);
            free(wh);
        } else if (fn == FN_COST_BATCH) {
            double *out = dalloc(BATCH_ROWS);
            rc = F(_segment_cost_batch)(mode, BATCH_ROWS, xs, ts, env, out);
            free(out);
        }
        free(xs);
        free(ts);
    }
    return rc;
}

/* ---------------------------------------------------------------------------------------------
 * Degenerate geometry (issue 15): the walls of geometry_cases.h, Shapely's answers */

/* The straight drive mode of this model (GEOMETRY_STRAIGHT) in *q and the index of its margin that
 * sees the walls in *j; 0 for a model without the table's body. */
static int geometry_mode(int *q, int *j)
{
    int i, c, mask[MM > 0 ? MM : 1];
    for (i = 0; i < GEOMETRY_N_MODELS; ++i) {
        if (strcmp(model_name, GEOMETRY_MODELS[i]) == 0) break;
    }
    if (i == GEOMETRY_N_MODELS) return 0;
    *q = GEOMETRY_STRAIGHT[i];
    *j = -1;
    wall_margin_mask(*q, mask);
    for (c = 0; c < F(_n_margins)(*q); ++c) {
        if (mask[c]) *j = c;
    }
    CHECK(*j >= 0, "mode %d has no margin that sees the walls", *q);
    return *j >= 0;
}

/* The body-frame segment w of the frame posed at p, in the world (the kernels' formula). */
static void geometry_to_world(const double *p, const double *w, double *out)
{
    const double c = cos(p[2]), s = sin(p[2]);
    out[0] = p[0] + c * w[0] - s * w[1];
    out[1] = p[1] + s * w[0] + c * w[1];
    out[2] = p[0] + c * w[2] - s * w[3];
    out[3] = p[1] + s * w[2] + c * w[3];
}

/* A world of one wall with no safety, a cap of 10 m, and optionally the grid. */
static world geometry_world(const double *wall, int with_grid)
{
    world w = make_world(1, 0);
    memcpy(w.walls, wall, 4 * sizeof(double));
    w.env.safety = 0.0;
    w.env.clearance_cap = 10.0;
    if (with_grid) {
        build_grid(&w, 0.5);
    }
    return w;
}

/* The cases are checked at each pose of GEOMETRY_POSES and turned by these (rad): a branch on an
 * exact zero that flips shows as a jump. */
static const double GEOMETRY_TURNS[3] = {0.0, 1e-12, -1e-12};

/* A state of the model at pose p of GEOMETRY_POSES turned by `turn`, its other components 0. */
static double *geometry_state(int p, double turn)
{
    double *x = dalloc(NS);
    int i;
    for (i = 0; i < NS; ++i) x[i] = (i < 3) ? GEOMETRY_POSES[p][i] : 0.0;
    x[2] += turn;
    return x;
}

/* Every case at every pose, and turned by +-1e-12 rad: apart, the distance (never negative);
 * penetrating, a negative margin; touching, exactly +0 (the tolerance policy) or, turned, within
 * 1e-9 of 0. Never -0. Brute force and grid agree to the bit. */
static void test_degenerate_margins(void)
{
    int q = 0, j = 0, p, r, c;
    if (!geometry_mode(&q, &j)) return;
    for (p = 0; p < GEOMETRY_N_POSES; ++p) {
        for (r = 0; r < 3; ++r) {
            for (c = 0; c < GEOMETRY_N_CASES; ++c) {
                const geometry_case *gc = &GEOMETRY_CASES[c];
                const double tol = r == 0 ? 1e-12 : 1e-11;
                double wall[4], *x = geometry_state(p, GEOMETRY_TURNS[r]), *m = dalloc(MM), *m2 = dalloc(MM);
                world brute, grid;
                geometry_to_world(GEOMETRY_POSES[p], gc->wall, wall);
                brute = geometry_world(wall, 0);
                grid = geometry_world(wall, 1);
                EXPECT(F(_margins)(q, x, &brute.env, m), OK, "margins(%s)", gc->family);
                EXPECT(F(_margins)(q, x, &grid.env, m2), OK, "margins(%s, grid)", gc->family);
                CHECK(same(m[j], m2[j]), "%s, pose %d turn %g: brute %.17g, grid %.17g", gc->family, p, GEOMETRY_TURNS[r],
                      m[j], m2[j]);
                CHECK(!(m[j] == 0.0 && signbit(m[j])), "%s, pose %d turn %g: margin -0", gc->family, p, GEOMETRY_TURNS[r]);
                if (gc->kind == 0) {
                    CHECK(m[j] >= 0.0 && fabs(m[j] - gc->value) <= tol, "%s, pose %d turn %g: apart by %.17g "
                          "(Shapely), margin %.17g", gc->family, p, GEOMETRY_TURNS[r], gc->value, m[j]);
                } else if (gc->kind == 2) {
                    CHECK(m[j] < 0.0, "%s, pose %d turn %g: penetrating (Shapely), margin %.17g", gc->family, p,
                          GEOMETRY_TURNS[r], m[j]);
                } else if (r == 0) {
                    CHECK(m[j] == 0.0, "%s, pose %d: touching (Shapely), margin %.17g, not 0", gc->family, p, m[j]);
                } else {
                    CHECK(fabs(m[j]) <= 1e-9, "%s, pose %d turn %g: touching (Shapely), margin %.17g", gc->family,
                          p, GEOMETRY_TURNS[r], m[j]);
                }
                free(x);
                free(m);
                free(m2);
                free_world(&brute);
                free_world(&grid);
            }
        }
    }
}

/* The swept-hull test through time_to_violation: a straight drive beside a wall 1e-9 m off the
 * left side (the Lipschitz test certifies nothing there, the sweep test decides) and past each
 * degenerate wall. Apart throughout: no violation; penetrating: the first violation at the first
 * contact, to the scan's step. */
static void test_degenerate_sweeps(void)
{
    int q = 0, j = 0, p, r, c;
    if (!geometry_mode(&q, &j)) return;
    for (p = 0; p < GEOMETRY_N_POSES; ++p) {
        for (r = 0; r < 3; ++r) {
            for (c = 0; c < GEOMETRY_N_SWEEPS; ++c) {
                const geometry_case *gc = &GEOMETRY_SWEEPS[c];
                world w = make_world(2, 0);
                double *x = geometry_state(p, GEOMETRY_TURNS[r]), t_hit = -1.0;
                int which = -2, rc;
                geometry_to_world(GEOMETRY_POSES[p], GEOMETRY_SLIDE, w.walls);
                geometry_to_world(GEOMETRY_POSES[p], gc->wall, w.walls + 4);
                w.env.safety = 0.0;
                rc = F(_time_to_violation)(q, x, GEOMETRY_T_CAP, &w.env, &t_hit, &which);
                if (gc->kind == 0) {
                    CHECK(rc == OK && t_hit == GEOMETRY_T_CAP && which == -1, "sweep past %s, pose %d turn %g: "
                          "apart throughout (Shapely), but %d %s, t_hit %.17g, which %d", gc->family, p, GEOMETRY_TURNS[r],
                          rc, rc_name(rc), t_hit, which);
                } else if (gc->kind == 2) {
                    CHECK(rc == OK && t_hit == 0.0 && which == j, "sweep past %s, pose %d turn %g: penetrating at "
                          "the start (Shapely), but %d, t_hit %.17g, which %d", gc->family, p, GEOMETRY_TURNS[r], rc, t_hit,
                          which);
                } else {
                    CHECK(rc == OK && which == j && t_hit >= gc->value - GEOMETRY_T_STEP - 1e-6
                          && t_hit <= gc->value + 1e-6, "sweep past %s, pose %d turn %g: first contact at %.4f s "
                          "(Shapely), but %d, t_hit %.17g, which %d", gc->family, p, GEOMETRY_TURNS[r], gc->value, rc, t_hit,
                          which);
                }
                free(x);
                free_world(&w);
            }
        }
    }
}

/* Codes a successful call of fn may return. */
static int success_code(int fn, int rc)
{
    if (fn == FN_TTV || fn == FN_TTV_BATCH) return rc == OK || rc == UNRESOLVED;
    if (fn == FN_SEARCH) return rc == OK || rc == TRUNCATED;
    if (fn == FN_TRANSITION) return rc == 0 || rc == 1;
    return rc == OK;
}

/* ---------------------------------------------------------------------------------------------
 * Groups */

static void test_constants(void)
{
    int q;
    const int bad[] = {-1, NM, NM + 1, INT_MIN, INT_MAX, -1000};
    size_t i;
    CHECK(NS > 0, "N_STATES = %d", NS);
    CHECK(NP >= 0, "N_PARAMS = %d", NP);
    CHECK(NM > 0, "N_MODES = %d", NM);
    CHECK(MM >= 0, "MAX_MARGINS = %d", MM);
    CHECK(MSEG > 1, "MAX_SEGMENTS = %d", MSEG);
    CHECK(OK == 0 && UNRESOLVED > 0 && TRUNCATED > 0, "success codes");
    CHECK(E_MODE < 0 && E_NULL < 0 && E_NONFINITE < 0 && E_ARG < 0, "error codes negative");
    CHECK(E_MODE != E_NULL && E_MODE != E_NONFINITE && E_MODE != E_ARG && E_NULL != E_NONFINITE
          && E_NULL != E_ARG && E_NONFINITE != E_ARG, "error codes distinct");
    for (q = 0; q < NM; ++q) {
        const int n = F(_n_margins)(q);
        CHECK(n >= 0 && n <= MM, "n_margins(%d) = %d, MAX_MARGINS = %d", q, n, MM);
    }
    for (i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        EXPECT(F(_n_margins)(bad[i]), E_MODE, "n_margins(%d)", bad[i]);
    }
}

static void test_valid_flow(void)
{
    world ws[3];
    int q, r, k, i;
    ws[0] = make_world(0, 0);
    ws[1] = make_world(30, 0);
    ws[2] = make_world(30, 1);
    for (k = 0; k < 3; ++k) {
        for (q = 0; q < NM; ++q) {
            for (r = 0; r < 6; ++r) {
                double *x0 = random_state(), *x = dalloc(NS), *x2 = dalloc(NS);
                const double t = (r == 0) ? 0.0 : (r == 1) ? 1e-300 : uniform(0.0, 3.0);
                int rc;
                for (i = 0; i < NS; ++i) x[i] = 12345.0;
                rc = F(_flow)(q, x0, t, &ws[k].env, x);
                EXPECT(rc, OK, "flow(mode %d, t %g, world %d)", q, t, k);
                if (r == 0) {
                    for (i = 0; i < NS; ++i) {
                        CHECK(close_to(x[i], x0[i], 1e-12), "flow(mode %d, t 0)[%d] = %.17g, x0 = %.17g", q, i,
                              x[i], x0[i]);
                    }
                }
                for (i = 0; i < NS; ++i) {
                    CHECK(x[i] != 12345.0, "flow(mode %d) left x[%d] unwritten", q, i);
                }
                /* the output may alias the input */
                for (i = 0; i < NS; ++i) x2[i] = x0[i];
                rc = F(_flow)(q, x2, t, &ws[k].env, x2);
                EXPECT(rc, OK, "flow in place (mode %d)", q);
                free(x0);
                free(x);
                free(x2);
            }
        }
    }
    for (k = 0; k < 3; ++k) free_world(&ws[k]);
}

static void test_valid_margins(void)
{
    world none = make_world(0, 0), brute = make_world(40, 0), grid;
    int q, r, i;
    grid = grid_twin(&brute, 0.5);
    for (q = 0; q < NM; ++q) {
        const int nmar = F(_n_margins)(q);
        for (r = 0; r < 40; ++r) {
            double *x = random_state();
            double *m0 = dalloc((size_t)nmar), *m1 = dalloc((size_t)nmar), *m2 = dalloc((size_t)nmar);
            if (r < 5) {  /* a few poses far from the state range but inside or near the grid */
                for (i = 0; i < NS; ++i) x[i] = uniform(-6.0, 8.0);
            }
            EXPECT(F(_margins)(q, x, &none.env, m0), OK, "margins(mode %d, no walls)", q);
            EXPECT(F(_margins)(q, x, &brute.env, m1), OK, "margins(mode %d, walls)", q);
            EXPECT(F(_margins)(q, x, &grid.env, m2), OK, "margins(mode %d, walls + grid)", q);
            for (i = 0; i < nmar; ++i) {
                CHECK(!isnan(m1[i]), "margins(mode %d)[%d] is NaN", q, i);
                CHECK(same(m1[i], m2[i]), "margins(mode %d)[%d]: brute force %.17g, grid %.17g", q, i, m1[i],
                      m2[i]);
                CHECK(m1[i] <= m0[i], "margins(mode %d)[%d]: walls raised the margin %.17g > %.17g", q, i, m1[i],
                      m0[i]);
            }
            free(x);
            free(m0);
            free(m1);
            free(m2);
        }
    }
    free_world(&none);
    free_world(&brute);
    free_world(&grid);
}

static void test_valid_time_to_violation(void)
{
    world ws[3];
    int q, r, k;
    const double caps[] = {0.0, 1e-9, 0.3, 1.0, 5.0, 40.0};
    ws[0] = make_world(0, 0);
    ws[1] = make_world(30, 0);
    ws[2] = grid_twin(&ws[1], 0.5);  /* same walls with the grid: identical answers */
    for (q = 0; q < NM; ++q) {
        const int nmar = F(_n_margins)(q);
        for (r = 0; r < 12; ++r) {
            double *x0 = random_state();
            const double cap = caps[r % 6];
            double th[3];
            int wh[3];
            for (k = 0; k < 3; ++k) {
                int rc;
                th[k] = -77.0;
                wh[k] = -77;
                rc = F(_time_to_violation)(q, x0, cap, &ws[k].env, &th[k], &wh[k]);
                CHECK(rc == OK || rc == UNRESOLVED, "time_to_violation(mode %d, cap %g, world %d) = %d %s", q, cap,
                      k, rc, rc_name(rc));
                CHECK(th[k] >= 0.0 && th[k] <= cap, "t_hit %.17g outside [0, %g]", th[k], cap);
                CHECK(wh[k] >= -1 && wh[k] < nmar, "which %d outside [-1, %d)", wh[k], nmar);
                if (rc == OK && wh[k] == -1) {
                    CHECK(th[k] == cap, "which = -1 but t_hit %.17g != t_cap %g", th[k], cap);
                }
            }
            CHECK(same(th[1], th[2]) && wh[1] == wh[2], "time_to_violation(mode %d): brute (%.17g, %d) != grid "
                  "(%.17g, %d)", q, th[1], wh[1], th[2], wh[2]);
            free(x0);
        }
    }
    for (k = 0; k < 3; ++k) free_world(&ws[k]);
}

static void test_valid_segment_cost(void)
{
    world w = make_world(10, 1);
    int q, r;
    for (q = 0; q < NM; ++q) {
        for (r = 0; r < 8; ++r) {
            double *x0 = random_state();
            const double t = (r == 0) ? 0.0 : uniform(0.0, 3.0);
            double J = -77.0;
            EXPECT(F(_segment_cost)(q, x0, t, &w.env, &J), OK, "segment_cost(mode %d, t %g)", q, t);
            if (r == 0) {
                CHECK(J == 0.0, "segment_cost(mode %d, t 0) = %.17g", q, J);
            }
            CHECK(isnan(J) || J >= -1e-12, "segment_cost(mode %d, t %g) = %.17g < 0", q, t, J);
            free(x0);
        }
    }
    free_world(&w);
}

static void test_valid_transition(void)
{
    world w = make_world(10, 0);
    int from, to, r, i;
    for (from = 0; from < NM; ++from) {
        for (to = 0; to < NM; ++to) {
            for (r = 0; r < 3; ++r) {
                double *x = random_state(), *out = dalloc(NS);
                int rc;
                for (i = 0; i < NS; ++i) out[i] = 12345.0;
                rc = F(_transition)(from, to, x, &w.env, out);
                CHECK(rc == 0 || rc == 1, "transition(%d -> %d) = %d %s", from, to, rc, rc_name(rc));
                if (to == from) {
                    CHECK(rc == 1, "self transition %d -> %d not enabled (%d)", from, to, rc);
                    for (i = 0; i < NS; ++i) {
                        CHECK(out[i] == x[i], "self transition %d changed x[%d]", from, i);
                    }
                }
                if (rc == 1) {
                    for (i = 0; i < NS; ++i) {
                        CHECK(out[i] != 12345.0, "transition(%d -> %d) left x_out[%d] unwritten", from, to, i);
                    }
                }
                free(x);
                free(out);
            }
        }
    }
    free_world(&w);
}

static void check_trace(const trace_t *b, int rc, const opts_t *o, int mode, int forced)
{
    int i;
    double sum = 0.0;
    CHECK(rc == OK || rc == TRUNCATED, "search(mode %d, forced %d) = %d %s", mode, forced, rc, rc_name(rc));
    CHECK(b->n_segments >= 0 && b->n_segments <= MSEG, "n_segments %d", b->n_segments);
    CHECK(b->forced_next >= -1 && b->forced_next < NM, "forced_next %d", b->forced_next);
    CHECK(b->nodes >= 0 && b->nodes <= o->max_nodes, "nodes %ld (budget %ld)", b->nodes, o->max_nodes);
    CHECK(b->explored >= 0 && b->blocked >= 0 && b->pruned >= 0, "negative counters");
    /* TRUNCATED only when the node budget is spent (a search whose last node is the budget's is OK) */
    CHECK(rc != TRUNCATED || b->nodes >= o->max_nodes, "TRUNCATED (%d) but nodes %ld of %ld", rc, b->nodes,
          o->max_nodes);
    if (b->n_segments > 0 && b->n_segments <= MSEG) {
        for (i = 0; i < b->n_segments; ++i) {
            CHECK(b->modes[i] >= 0 && b->modes[i] < NM, "modes[%d] = %d", i, b->modes[i]);
            CHECK(b->dwells[i] >= 0.0 && b->dwells[i] <= o->t_max + 1e-12, "dwells[%d] = %.17g", i, b->dwells[i]);
            sum += b->dwells[i];
        }
        CHECK(fabs(sum - o->horizon) <= 1e-9, "dwells sum to %.17g, horizon %g", sum, o->horizon);
        CHECK(isfinite(b->cost) && b->cost >= -1e-12, "cost %.17g", b->cost);
        if (forced >= 0) {
            CHECK(b->modes[0] == forced, "forced %d but the trace starts with %d", forced, b->modes[0]);
        }
    }
}

static void test_valid_search(void)
{
    world brute = make_world(20, 0), grid;
    int q, r, forced;
    grid = grid_twin(&brute, 0.5);
    for (q = 0; q < NM; ++q) {
        for (r = 0; r < 3; ++r) {
            double *x0 = random_state();
            opts_t o = default_opts();
            trace_t *b1 = (trace_t *)xmalloc(sizeof(trace_t)), *b2 = (trace_t *)xmalloc(sizeof(trace_t));
            trace_t *b3 = (trace_t *)xmalloc(sizeof(trace_t));
            int rc1, rc2, rc3;
            forced = (r == 2) ? (q + 1) % NM : -1;
            o.max_nodes = 5000;
            rc1 = F(_search)(q, forced, x0, &brute.env, &o, &the_ws, b1);
            check_trace(b1, rc1, &o, q, forced);
            rc2 = F(_search)(q, forced, x0, &grid.env, &o, &the_ws, b2);
            check_trace(b2, rc2, &o, q, forced);
            CHECK(rc1 == rc2 && b1->n_segments == b2->n_segments && same(b1->cost, b2->cost)
                  && b1->nodes == b2->nodes, "search(mode %d): brute force and grid differ", q);
            o.bound = 0;
            rc3 = F(_search)(q, forced, x0, &brute.env, &o, &the_ws, b3);
            check_trace(b3, rc3, &o, q, forced);
            if (rc1 == OK && rc3 == OK) {
                CHECK(close_to(b1->cost, b3->cost, 1e-9),
                      "search(mode %d): the bound changed the trace (cost %.17g vs %.17g)", q, b1->cost, b3->cost);
            }
            /* a budget of one node: TRUNCATED (or OK when that node ends everything) */
            o.bound = 1;
            o.max_nodes = 1;
            rc3 = F(_search)(q, forced, x0, &brute.env, &o, &the_ws, b3);
            check_trace(b3, rc3, &o, q, forced);
            /* the longest trace the options allow: horizon / t_min = MAX_SEGMENTS - 1 */
            o.t_min = 0.01;
            o.t_max = 0.01;
            o.horizon = 0.01 * (MSEG - 1);
            o.max_nodes = 300;
            rc3 = F(_search)(q, forced, x0, &brute.env, &o, &the_ws, b3);
            check_trace(b3, rc3, &o, q, forced);
            free(x0);
            free(b1);
            free(b2);
            free(b3);
        }
    }
    free_world(&brute);
    free_world(&grid);
}

/* The controller step: with no budget it commands the search's first segment; with a budget of
 * one evaluation it follows the rest of the committed trace (FALLBACK) or goes to the safe mode;
 * the counters count; bad arguments are refused. */
static void test_controller(void)
{
    world w = make_world(20, 1);
    int q, r;
    for (q = 0; q < NM; ++q) {
        for (r = 0; r < 3; ++r) {
            double *x = random_state();
            ctrl_opts_t co;
            ctrl_t *c = (ctrl_t *)xmalloc(sizeof(ctrl_t));
            cmd_t *cmd = (cmd_t *)xmalloc(sizeof(cmd_t));
            trace_t *best = (trace_t *)xmalloc(sizeof(trace_t));
            ws_t *ws = (ws_t *)xmalloc(sizeof(ws_t));
            int rc, step;
            double now = 0.0;
            memset(&co, 0, sizeof co);
            co.search = default_opts();
            co.search.max_nodes = 5000;
            co.t_run = (r == 1) ? 0.05 : 0.0;
            co.safe_mode = K(_SAFE_MODE);
            CHECK(F(_controller_init)(c, &w.env, &co, ws) == OK, "controller_init(mode %d)", q);
            rc = F(_controller_step)(c, now, q, x, cmd);
            CHECK(rc == OK, "controller_step(mode %d) = %d", q, rc);
            if (co.t_run == 0.0) {  /* the same as the search from x */
                int rs = F(_search)(q, -1, x, &w.env, &co.search, &the_ws, best);
                CHECK(rs == OK || rs == TRUNCATED, "search(mode %d)", q);
                CHECK((cmd->status == K(_CMD_DECIDED)) == (best->n_segments > 0), "step %d vs %d segments",
                      cmd->status, best->n_segments);
                if (best->n_segments > 0) {
                    CHECK(cmd->to_mode == best->modes[0] && same(cmd->dwell, best->dwells[0])
                              && same(cmd->trace.cost, best->cost),
                          "step(mode %d): %d for %.17g, search %d for %.17g", q, cmd->to_mode, cmd->dwell,
                          best->modes[0], best->dwells[0]);
                }
            }
            co.search.max_evals = 1;
            for (step = 0; step < 8 && cmd->status != K(_CMD_BLOCKED); ++step) {
                const int mode = cmd->to_mode;
                double *xn = dalloc(NS);
                CHECK(F(_flow)(mode, x, cmd->dwell, &w.env, xn) == OK, "flow");
                now += cmd->dwell;
                memcpy(x, xn, sizeof(double) * NS);
                free(xn);
                rc = F(_controller_step)(c, now, mode, x, cmd);
                CHECK(rc == OK, "controller_step(budget 1) = %d", rc);
                CHECK(cmd->status != K(_CMD_DECIDED) || cmd->trace.n_segments > 0, "a decided step has its trace");
                CHECK(cmd->status == K(_CMD_DECIDED) || cmd->status == K(_CMD_BLOCKED) || cmd->truncated,
                      "only a truncated search falls back (status %d)", cmd->status);
                if (cmd->status == K(_CMD_FALLBACK)) {
                    CHECK(cmd->trace.n_segments > 0 && cmd->dwell > 0.0, "a fallback has the rest of a trace");
                } else if (cmd->status == K(_CMD_SAFE)) {
                    CHECK(cmd->to_mode == K(_SAFE_MODE) && cmd->trace.n_segments == 0, "the safe mode");
                }
            }
            CHECK(c->steps == step + 1 && c->truncated <= c->steps && c->fallbacks + c->safe_stops <= c->truncated,
                  "counters: %ld steps, %ld truncated, %ld fallbacks, %ld safe", c->steps, c->truncated,
                  c->fallbacks, c->safe_stops);
            EXPECT(F(_controller_step)(c, now, q, NULL, cmd), E_NULL, "controller_step(x NULL)");
            EXPECT(F(_controller_step)(c, now, q, x, NULL), E_NULL, "controller_step(cmd NULL)");
            EXPECT(F(_controller_step)(c, NAN, q, x, cmd), E_NONFINITE, "controller_step(now NaN)");
            EXPECT(F(_controller_step)(c, now, NM, x, cmd), E_MODE, "controller_step(mode NM)");
            EXPECT(F(_controller_init)(c, &w.env, &co, NULL), E_NULL, "controller_init(ws NULL)");
            co.t_run = 2.0 * co.search.t_min;
            EXPECT(F(_controller_init)(c, &w.env, &co, ws), E_ARG, "controller_init(t_run > t_min)");
            free(x);
            free(c);
            free(cmd);
            free(best);
            free(ws);
        }
    }
    free_world(&w);
}

static void test_batch(void)
{
    world w = make_world(15, 1);
    const int n = 5;
    int q, i, k;
    for (q = 0; q < NM; ++q) {
        const int nmar = F(_n_margins)(q);
        double *xs = dalloc((size_t)n * NS), *ts = dalloc(n), *out = dalloc((size_t)n * NS);
        double *mo = dalloc((size_t)n * MM), *J = dalloc(n), *th = dalloc(n);
        int *wh = ialloc(n);
        for (i = 0; i < n * NS; ++i) xs[i] = uniform(0.1, 1.9);
        for (i = 0; i < n; ++i) ts[i] = uniform(0.0, 2.0);
        EXPECT(F(_flow_batch)(q, n, xs, ts, &w.env, out), OK, "flow_batch(mode %d)", q);
        EXPECT(F(_margins_batch)(q, n, xs, &w.env, mo), OK, "margins_batch(mode %d)", q);
        EXPECT2(F(_time_to_violation_batch)(q, n, xs, ts, &w.env, th, wh), OK, UNRESOLVED,
                "time_to_violation_batch(mode %d)", q);
        EXPECT(F(_segment_cost_batch)(q, n, xs, ts, &w.env, J), OK, "segment_cost_batch(mode %d)", q);
        for (i = 0; i < n; ++i) {
            double x1[NS], m1[MM > 0 ? MM : 1], J1 = 0.0, t1 = 0.0;
            int w1 = 0;
            F(_flow)(q, xs + i * NS, ts[i], &w.env, x1);
            F(_margins)(q, xs + i * NS, &w.env, m1);
            F(_time_to_violation)(q, xs + i * NS, ts[i], &w.env, &t1, &w1);
            F(_segment_cost)(q, xs + i * NS, ts[i], &w.env, &J1);
            for (k = 0; k < NS; ++k) CHECK(same(x1[k], out[i * NS + k]), "flow_batch row %d differs", i);
            for (k = 0; k < nmar; ++k) CHECK(same(m1[k], mo[i * MM + k]), "margins_batch row %d differs", i);
            CHECK(same(t1, th[i]) && w1 == wh[i], "time_to_violation_batch row %d differs", i);
            CHECK(same(J1, J[i]), "segment_cost_batch row %d differs", i);
        }
        /* n = 0: nothing is read, NULL arrays are fine */
        EXPECT(F(_flow_batch)(q, 0, NULL, NULL, &w.env, NULL), OK, "flow_batch(n 0, NULL arrays)");
        EXPECT(F(_margins_batch)(q, 0, NULL, &w.env, NULL), OK, "margins_batch(n 0, NULL arrays)");
        EXPECT(F(_time_to_violation_batch)(q, 0, NULL, NULL, &w.env, NULL, NULL), OK,
               "time_to_violation_batch(n 0, NULL arrays)");
        EXPECT(F(_segment_cost_batch)(q, 0, NULL, NULL, &w.env, NULL), OK, "segment_cost_batch(n 0, NULL arrays)");
        /* negative counts */
        for (k = 0; k < 2; ++k) {
            const int bad = k ? INT_MIN : -1;
            EXPECT(F(_flow_batch)(q, bad, xs, ts, &w.env, out), E_ARG, "flow_batch(n %d)", bad);
            EXPECT(F(_margins_batch)(q, bad, xs, &w.env, mo), E_ARG, "margins_batch(n %d)", bad);
            EXPECT(F(_time_to_violation_batch)(q, bad, xs, ts, &w.env, th, wh), E_ARG,
                   "time_to_violation_batch(n %d)", bad);
            EXPECT(F(_segment_cost_batch)(q, bad, xs, ts, &w.env, J), E_ARG, "segment_cost_batch(n %d)", bad);
        }
        /* each array NULL with n > 0 */
        EXPECT(F(_flow_batch)(q, n, NULL, ts, &w.env, out), E_NULL, "flow_batch(x0 NULL)");
        EXPECT(F(_flow_batch)(q, n, xs, NULL, &w.env, out), E_NULL, "flow_batch(t NULL)");
        EXPECT(F(_flow_batch)(q, n, xs, ts, &w.env, NULL), E_NULL, "flow_batch(x NULL)");
        EXPECT(F(_flow_batch)(q, n, xs, ts, NULL, out), E_NULL, "flow_batch(env NULL)");
        EXPECT(F(_margins_batch)(q, n, NULL, &w.env, mo), E_NULL, "margins_batch(x NULL)");
        EXPECT(F(_margins_batch)(q, n, xs, &w.env, NULL), E_NULL, "margins_batch(m NULL)");
        EXPECT(F(_margins_batch)(q, n, xs, NULL, mo), E_NULL, "margins_batch(env NULL)");
        EXPECT(F(_time_to_violation_batch)(q, n, NULL, ts, &w.env, th, wh), E_NULL, "ttv_batch(x0 NULL)");
        EXPECT(F(_time_to_violation_batch)(q, n, xs, NULL, &w.env, th, wh), E_NULL, "ttv_batch(t_cap NULL)");
        EXPECT(F(_time_to_violation_batch)(q, n, xs, ts, &w.env, NULL, wh), E_NULL, "ttv_batch(t_hit NULL)");
        EXPECT(F(_time_to_violation_batch)(q, n, xs, ts, &w.env, th, NULL), E_NULL, "ttv_batch(which NULL)");
        EXPECT(F(_time_to_violation_batch)(q, n, xs, ts, NULL, th, wh), E_NULL, "ttv_batch(env NULL)");
        EXPECT(F(_segment_cost_batch)(q, n, NULL, ts, &w.env, J), E_NULL, "segment_cost_batch(x0 NULL)");
        EXPECT(F(_segment_cost_batch)(q, n, xs, NULL, &w.env, J), E_NULL, "segment_cost_batch(t NULL)");
        EXPECT(F(_segment_cost_batch)(q, n, xs, ts, &w.env, NULL), E_NULL, "segment_cost_batch(J NULL)");
        EXPECT(F(_segment_cost_batch)(q, n, xs, ts, NULL, J), E_NULL, "segment_cost_batch(env NULL)");
        /* a bad row in the middle stops the batch with its code */
        xs[2 * NS] = NAN;
        EXPECT(F(_flow_batch)(q, n, xs, ts, &w.env, out), E_NONFINITE, "flow_batch(NaN in row 2)");
        EXPECT(F(_margins_batch)(q, n, xs, &w.env, mo), E_NONFINITE, "margins_batch(NaN in row 2)");
        EXPECT(F(_time_to_violation_batch)(q, n, xs, ts, &w.env, th, wh), E_NONFINITE, "ttv_batch(NaN in row 2)");
        EXPECT(F(_segment_cost_batch)(q, n, xs, ts, &w.env, J), E_NONFINITE, "segment_cost_batch(NaN in row 2)");
        xs[2 * NS] = 0.5;
        ts[3] = -1.0;
        EXPECT(F(_flow_batch)(q, n, xs, ts, &w.env, out), E_ARG, "flow_batch(t < 0 in row 3)");
        EXPECT(F(_time_to_violation_batch)(q, n, xs, ts, &w.env, th, wh), E_ARG, "ttv_batch(t_cap < 0 in row 3)");
        EXPECT(F(_segment_cost_batch)(q, n, xs, ts, &w.env, J), E_ARG, "segment_cost_batch(t < 0 in row 3)");
        ts[3] = 0.5;
        free(xs);
        free(ts);
        free(out);
        free(mo);
        free(J);
        free(th);
        free(wh);
    }
    /* bad modes in the batch forms */
    {
        double *xs = dalloc(NS), *ts = dalloc(1), *out = dalloc(NS), *mo = dalloc(MM), *J = dalloc(1);
        double *th = dalloc(1);
        int *wh = ialloc(1);
        for (i = 0; i < NS; ++i) xs[i] = 0.5;
        ts[0] = 0.5;
        EXPECT(F(_flow_batch)(NM, 1, xs, ts, &w.env, out), E_MODE, "flow_batch(mode N_MODES)");
        EXPECT(F(_margins_batch)(-1, 1, xs, &w.env, mo), E_MODE, "margins_batch(mode -1)");
        EXPECT(F(_time_to_violation_batch)(INT_MAX, 1, xs, ts, &w.env, th, wh), E_MODE, "ttv_batch(mode INT_MAX)");
        EXPECT(F(_segment_cost_batch)(INT_MIN, 1, xs, ts, &w.env, J), E_MODE, "segment_cost_batch(mode INT_MIN)");
        free(xs);
        free(ts);
        free(out);
        free(mo);
        free(J);
        free(th);
        free(wh);
    }
    free_world(&w);
}

/* NULL for every pointer argument of every function. */
static void test_null_pointers(void)
{
    world w = make_world(10, 1);
    double *x = random_state(), t_hit = 0.0;
    int which = 0, fn, q;
    opts_t o = default_opts();
    trace_t *best = (trace_t *)xmalloc(sizeof(trace_t));
    for (q = 0; q < NM; ++q) {
        for (fn = 0; fn < FN_COUNT; ++fn) {
            EXPECT(call_fn(fn, q, x, 0.5, NULL), E_NULL, "%s(mode %d, env NULL)", FN_NAME[fn], q);
            EXPECT(call_fn(fn, q, NULL, 0.5, &w.env), E_NULL, "%s(mode %d, state NULL)", FN_NAME[fn], q);
            if (NP > 0) {
                env_t e = w.env;
                e.params = NULL;
                EXPECT(call_fn(fn, q, x, 0.5, &e), E_NULL, "%s(mode %d, params NULL)", FN_NAME[fn], q);
            }
        }
        EXPECT(F(_flow)(q, x, 0.5, &w.env, NULL), E_NULL, "flow(x NULL)");
        EXPECT(F(_margins)(q, x, &w.env, NULL), E_NULL, "margins(m NULL)");
        EXPECT(F(_time_to_violation)(q, x, 0.5, &w.env, NULL, &which), E_NULL, "time_to_violation(t_hit NULL)");
        EXPECT(F(_time_to_violation)(q, x, 0.5, &w.env, &t_hit, NULL), E_NULL, "time_to_violation(which NULL)");
        EXPECT(F(_segment_cost)(q, x, 0.5, &w.env, NULL), E_NULL, "segment_cost(J NULL)");
        EXPECT(F(_transition)(q, q, x, &w.env, NULL), E_NULL, "transition(x_out NULL)");
        EXPECT(F(_transition)(q, (q + 1) % NM, x, &w.env, NULL), E_NULL, "transition(x_out NULL, other mode)");
        EXPECT(F(_search)(q, -1, x, &w.env, NULL, &the_ws, best), E_NULL, "search(opts NULL)");
        EXPECT(F(_search)(q, -1, x, &w.env, &o, &the_ws, NULL), E_NULL, "search(best NULL)");
        EXPECT(F(_search)(q, -1, x, &w.env, NULL, &the_ws, NULL), E_NULL, "search(opts, best NULL)");
        EXPECT(F(_search)(q, -1, x, &w.env, &o, NULL, best), E_NULL, "search(workspace NULL)");
        EXPECT(F(_search)(q, -1, NULL, NULL, NULL, &the_ws, NULL), E_NULL, "search(everything NULL)");
        EXPECT(F(_flow)(q, NULL, 0.5, NULL, NULL), E_NULL, "flow(everything NULL)");
    }
    free(x);
    free(best);
    free_world(&w);
}

/* Bad counts and numbers in the environment, for every function. */
static void test_bad_env(void)
{
    double *x = random_state();
    int fn, q, c;
    for (q = 0; q < NM; ++q) {
        for (fn = 0; fn < FN_COUNT; ++fn) {
            for (c = 0; c < 16; ++c) {
                world w = make_world(c == 0 ? 0 : 8, 0);
                const char *what = "";
                int want = E_ARG, want2 = -999, rc;
                switch (c) {
                case 0: what = "n_walls 0, walls NULL"; want = OK; break;
                case 1: what = "n_walls -1"; w.env.n_walls = -1; break;
                case 2: what = "n_walls INT_MIN"; w.env.n_walls = INT_MIN; break;
                case 3: what = "n_walls -1, walls NULL"; w.env.n_walls = -1; w.env.walls = NULL; break;
                case 4: what = "walls NULL, n_walls 8"; w.env.walls = NULL; want2 = E_NULL; break;
                case 5: what = "safety -1"; w.env.safety = -1.0; break;
                case 6: what = "safety NaN"; w.env.safety = NAN; break;
                case 7: what = "safety inf"; w.env.safety = INFINITY; break;
                case 8: what = "clearance_cap 0"; w.env.clearance_cap = 0.0; break;
                case 9: what = "clearance_cap -1"; w.env.clearance_cap = -1.0; break;
                case 10: what = "clearance_cap NaN"; w.env.clearance_cap = NAN; break;
                case 11: what = "clearance_cap inf"; w.env.clearance_cap = INFINITY; break;
                case 12: what = "safety -0"; w.env.safety = -0.0; want = OK; break;
                case 13: what = "n_walls 0, walls set"; w.env.n_walls = 0; want = OK; break;
                case 14: what = "safety huge"; w.env.safety = 1e300; want = OK; break;
                default: what = "clearance_cap tiny"; w.env.clearance_cap = 1e-300; want = OK; break;
                }
                rc = call_fn(fn, q, x, 0.5, &w.env);
                if (want == OK) {
                    CHECK(success_code(fn, rc), "%s(mode %d, %s) returned %d %s", FN_NAME[fn], q, what, rc,
                          rc_name(rc));
                } else if (want2 != -999) {
                    EXPECT2(rc, want, want2, "%s(mode %d, %s)", FN_NAME[fn], q, what);
                } else {
                    EXPECT(rc, want, "%s(mode %d, %s)", FN_NAME[fn], q, what);
                }
                free_world(&w);
            }
        }
    }
    free(x);
}

/* A grid with bad fields. Fields the kernel cannot afford to check (offsets that disagree with the
 * size of cell_walls) are not tried; counts and pointers it can check must give ERR_ARG. A
 * non-finite cell or origin fits no bucketing of the walls: ERR_ARG, or answers equal to brute
 * force (an infinite origin must not hide every wall). Nothing may read outside the arrays. */
static void test_bad_grid(void)
{
    double *x = random_state();
    int fn, q, c;
    for (q = 0; q < NM; ++q) {
        for (fn = 0; fn < FN_COUNT; ++fn) {
            for (c = 0; c < 12; ++c) {
                world w = make_world(8, 1);
                const char *what = "";
                int rc, may_succeed = 0;
                switch (c) {
                case 0: what = "cell_walls NULL"; w.env.cell_walls = NULL; break;
                case 1: what = "grid_nx 0"; w.env.grid_nx = 0; break;
                case 2: what = "grid_nx -3"; w.env.grid_nx = -3; break;
                case 3: what = "grid_ny 0"; w.env.grid_ny = 0; break;
                case 4: what = "grid_ny INT_MIN"; w.env.grid_ny = INT_MIN; break;
                case 5: what = "grid_cell 0"; w.env.grid_cell = 0.0; break;
                case 6: what = "grid_cell -0.5"; w.env.grid_cell = -0.5; break;
                case 7: what = "grid_cell NaN"; w.env.grid_cell = NAN; break;
                case 8: what = "grid_cell inf"; w.env.grid_cell = INFINITY; may_succeed = 1; break;
                case 9: what = "grid_x0 NaN"; w.env.grid_x0 = NAN; may_succeed = 1; break;
                case 10: what = "grid_y0 -inf"; w.env.grid_y0 = -INFINITY; may_succeed = 1; break;
                /* finite but not the cell the walls were bucketed with: undetectable, so only memory
                 * safety is asked for */
                default: what = "grid_cell 1e-300"; w.env.grid_cell = 1e-300; may_succeed = 2; break;
                }
                rc = call_fn(fn, q, x, 0.5, &w.env);
                if (may_succeed) {
                    CHECK(rc == E_ARG || success_code(fn, rc), "%s(mode %d, %s) returned %d %s", FN_NAME[fn], q,
                          what, rc, rc_name(rc));
                    if (fn == FN_MARGINS && rc == OK && may_succeed == 1) {
                        /* accepted: then it must answer as brute force does (no wall may vanish) */
                        world brute = w;
                        const int nmar = F(_n_margins)(q);
                        double *y = dalloc(NS), *m1 = dalloc((size_t)nmar), *m2 = dalloc((size_t)nmar);
                        int r, i;
                        brute.env.cell_start = NULL;
                        brute.env.cell_walls = NULL;
                        for (r = 0; r < 8; ++r) {
                            for (i = 0; i < NS; ++i) y[i] = (r == 0) ? 1.0 : uniform(0.1, 1.9);
                            F(_margins)(q, y, &brute.env, m1);
                            EXPECT(F(_margins)(q, y, &w.env, m2), OK, "margins(mode %d, %s)", q, what);
                            for (i = 0; i < nmar; ++i) {
                                CHECK(same(m1[i], m2[i]), "margins(mode %d, %s)[%d]: brute force %.17g, grid %.17g "
                                      "(a wall vanished)", q, what, i, m1[i], m2[i]);
                            }
                        }
                        free(y);
                        free(m1);
                        free(m2);
                    }
                } else {
                    EXPECT(rc, E_ARG, "%s(mode %d, %s)", FN_NAME[fn], q, what);
                }
                free_world(&w);
            }
        }
    }
    free(x);
}

/* A grid whose cell count grid_nx * grid_ny overflows int: the header asks for nx*ny + 1 offsets,
 * which no int can index, so the env is invalid (ERR_ARG). The pose is put where the unchecked
 * cell index iy * nx + ix would overflow. */
static void test_grid_overflow(void)
{
    world w = make_world(8, 1);
    double *x = random_state();
    int fn, q;
    w.env.grid_nx = 65536;
    w.env.grid_ny = 65536;
    w.env.grid_x0 = 0.0;
    w.env.grid_y0 = 0.0;
    w.env.grid_cell = 1.0;
    for (q = 0; q < NM; ++q) {
        for (fn = 0; fn < FN_COUNT; ++fn) {
            int i;
            for (i = 0; i < NS; ++i) x[i] = 0.5;
            if (NS >= 2) {
                x[0] = 1000.5;
                x[1] = 40000.5;
            }
            EXPECT(call_fn(fn, q, x, 0.5, &w.env), E_ARG, "%s(mode %d, grid 65536 x 65536)", FN_NAME[fn], q);
        }
    }
    free(x);
    free_world(&w);
}

/* The grid lists walls the environment does not have: wall indices >= n_walls or < 0, walls NULL
 * with n_walls 0 (the walls were cleared but the grid kept), negative offsets. The kernel must not
 * read outside walls or cell_walls: ERR_ARG, or a success code, and then a collision margin at a
 * pose on the listed wall that does not report clearance (NaN or < 0 count as violated). */
static void set_bad_grid(world *w, int c)
{
    const int ncell = w->env.grid_nx * w->env.grid_ny, n_items = w->cell_start[ncell];
    int i;
    switch (c) {
    case 0: for (i = 0; i < n_items; ++i) w->cell_walls[i] = w->env.n_walls; break;
    case 1: for (i = 0; i < n_items; ++i) w->cell_walls[i] = -1; break;
    case 2: for (i = 0; i < n_items; ++i) w->cell_walls[i] = INT_MAX; break;
    case 3: w->env.n_walls = 0; w->env.walls = NULL; break;
    default: for (i = 0; i <= ncell; ++i) w->cell_start[i] -= 1000; break;
    }
}

static const char *const BAD_GRID_NAME[5] = {
    "cell_walls entries = n_walls", "cell_walls entries -1", "cell_walls entries INT_MAX",
    "n_walls 0, walls NULL, grid kept", "cell_start offsets negative"
};

static void test_grid_bad_index(void)
{
    double *x = random_state(), *on = dalloc(NS);
    int fn, q, c, i;
    for (i = 0; i < NS; ++i) on[i] = 1.0;  /* on wall 0 */
    for (q = 0; q < NM; ++q) {
        const int nmar = F(_n_margins)(q);
        int mask[MM > 0 ? MM : 1];
        wall_margin_mask(q, mask);
        for (c = 0; c < 5; ++c) {
            for (fn = 0; fn < FN_COUNT; ++fn) {
                world w = make_world(8, 1);
                int rc;
                set_bad_grid(&w, c);
                rc = call_fn(fn, q, x, 0.5, &w.env);
                CHECK(rc == E_ARG || success_code(fn, rc), "%s(mode %d, %s) returned %d %s", FN_NAME[fn], q,
                      BAD_GRID_NAME[c], rc, rc_name(rc));
                free_world(&w);
            }
            {
                world w = make_world(8, 1);
                double *m = dalloc((size_t)nmar);
                int rc;
                set_bad_grid(&w, c);
                rc = F(_margins)(q, on, &w.env, m);
                CHECK(rc == E_ARG || rc == OK, "margins(mode %d, %s) returned %d", q, BAD_GRID_NAME[c], rc);
                for (i = 0; rc == OK && i < nmar; ++i) {
                    CHECK(!mask[i] || !(m[i] >= 0.0), "margins(mode %d, %s)[%d] = %.17g on a listed wall: "
                          "the wall vanished", q, BAD_GRID_NAME[c], i, m[i]);
                }
                free(m);
                free_world(&w);
            }
        }
    }
    free(x);
    free(on);
}

/* A long dwell past a small wall with a small clearance cap: the margins at the ends of the
 * dwell visit no grid cell, but certifying the dwell sweeps the body's path, which visits the
 * wall's cell; with a bad grid that must not read outside the arrays either. */
static void test_grid_bad_sweep(void)
{
    const double headings[] = {0.0, 1.5707963267948966, 3.141592653589793, -1.5707963267948966};
    int q, c, h, i;
    for (q = 0; q < NM; ++q) {
        for (c = 0; c <= 5; ++c) {
            for (h = 0; h < 4; ++h) {
                world w = make_world(1, 0);
                double *x = dalloc(NS), t_hit = 0.0;
                int which = 0, rc;
                w.walls[0] = 0.0;
                w.walls[1] = 0.0;
                w.walls[2] = 0.1;
                w.walls[3] = 0.0;
                build_grid(&w, 0.5);
                w.env.clearance_cap = 0.05;
                w.env.safety = 0.0;
                if (c < 5) set_bad_grid(&w, c);  /* c = 5: the intact grid */
                for (i = 0; i < NS; ++i) x[i] = 0.0;
                /* start 1.5 m before the wall, 0.6 m beside its line, heading along it */
                x[0] = -1.5 * cos(headings[h]) - 0.6 * sin(headings[h]);
                if (NS > 1) x[1] = -1.5 * sin(headings[h]) + 0.6 * cos(headings[h]);
                if (NS > 2) x[2] = headings[h];
                rc = F(_time_to_violation)(q, x, 3.0, &w.env, &t_hit, &which);
                CHECK(rc == E_ARG || rc == OK || rc == UNRESOLVED, "time_to_violation(mode %d, heading %g, %s) "
                      "returned %d", q, headings[h], c < 5 ? BAD_GRID_NAME[c] : "intact grid", rc);
                free(x);
                free_world(&w);
            }
        }
    }
}

/* Huge finite poses with the grid (the cell range must not overflow the int cast) and without:
 * the grid answers as brute force does, and every function copes. */
static void test_far_pose(void)
{
    world brute = make_world(12, 0), grid;
    const double far[] = {1e18, -1e18, 1e300, -1e300, DBL_MAX, -DBL_MAX, 3e9, -3e9, 1e-310};
    int q, k, j, i, fn;
    grid = grid_twin(&brute, 0.5);
    for (q = 0; q < NM; ++q) {
        const int nmar = F(_n_margins)(q);
        for (k = 0; k < (int)(sizeof far / sizeof far[0]); ++k) {
            for (j = 0; j < 4; ++j) {
                double *x = random_state(), *m1 = dalloc((size_t)nmar), *m2 = dalloc((size_t)nmar);
                /* j = 0: the first component far (x of a pose), 1: the second (y), 2: both, with
                 * opposite signs, 3: every component (curvatures too: only margins and flow) */
                for (i = 0; i < NS; ++i) {
                    if ((j == 0 && i == 0) || (j == 1 && i == 1) || (j == 2 && i < 2) || j == 3) {
                        x[i] = far[k] * (i % 2 ? -1.0 : 1.0);
                    }
                }
                EXPECT(F(_margins)(q, x, &brute.env, m1), OK, "margins(mode %d, pose %g [%d], walls)", q, far[k], j);
                EXPECT(F(_margins)(q, x, &grid.env, m2), OK, "margins(mode %d, pose %g [%d], grid)", q, far[k], j);
                for (i = 0; i < nmar; ++i) {
                    CHECK(same(m1[i], m2[i]), "margins(mode %d, pose %g [%d])[%d]: brute %.17g, grid %.17g", q,
                          far[k], j, i, m1[i], m2[i]);
                }
                for (fn = 0; fn < FN_COUNT; ++fn) {
                    int rc;
                    if (j == 3 && fn != FN_FLOW && fn != FN_MARGINS_BATCH && fn != FN_TRANSITION) continue;
                    rc = call_fn(fn, q, x, 0.3, &grid.env);
                    CHECK(success_code(fn, rc), "%s(mode %d, pose %g [%d], grid) returned %d %s", FN_NAME[fn], q,
                          far[k], j, rc, rc_name(rc));
                }
                free(x);
                free(m1);
                free(m2);
            }
        }
    }
    free_world(&brute);
    free_world(&grid);
}

static int documented(int fn, int rc)
{
    return success_code(fn, rc) || rc == E_MODE || rc == E_NULL || rc == E_NONFINITE || rc == E_ARG;
}

/* Non-finite wall coordinates. The kernels may refuse them (ERR_ARG / ERR_NONFINITE) or compute,
 * but a wall they cannot measure must not vanish: with the body on wall 0 and one of its
 * coordinates NaN, the collision margin must not report clearance (it must be NaN or < 0, both of
 * which count as violated). Infinite coordinates only need a documented code. */
static void test_nonfinite_walls(void)
{
    const double bad[] = {NAN, INFINITY, -INFINITY};
    int q, fn, c, k, g, i;
    double *x = dalloc(NS);
    for (i = 0; i < NS; ++i) x[i] = 1.0;  /* pose (1, 1): on wall 0, from (0, 1) to (2, 1) */
    for (q = 0; q < NM; ++q) {
        const int nmar = F(_n_margins)(q);
        double *m_none = dalloc((size_t)nmar), *m_wall = dalloc((size_t)nmar), *m = dalloc((size_t)nmar);
        world none = make_world(0, 0), w0 = make_world(6, 0);
        EXPECT(F(_margins)(q, x, &none.env, m_none), OK, "margins(mode %d, no walls)", q);
        EXPECT(F(_margins)(q, x, &w0.env, m_wall), OK, "margins(mode %d, walls)", q);
        for (g = 0; g < 2; ++g) {
            for (c = 0; c < 4; ++c) {
                for (k = 0; k < 3; ++k) {
                    world w = make_world(6, g);
                    int rc;
                    w.walls[c] = bad[k];
                    for (fn = 0; fn < FN_COUNT; ++fn) {
                        rc = call_fn(fn, q, x, 0.3, &w.env);
                        CHECK(documented(fn, rc), "%s(mode %d, wall 0 coordinate %d = %g, grid %d) returned %d",
                              FN_NAME[fn], q, c, bad[k], g, rc);
                    }
                    rc = F(_margins)(q, x, &w.env, m);
                    CHECK(documented(FN_MARGINS, rc), "margins(mode %d, wall coordinate %g) returned %d", q, bad[k], rc);
                    if (rc == OK && isnan(bad[k])) {
                        for (i = 0; i < nmar; ++i) {
                            if (!same(m_wall[i], m_none[i])) {  /* a margin that sees the walls */
                                CHECK(!(m[i] >= 0.0), "margins(mode %d)[%d] = %.17g with the body on a wall whose "
                                      "coordinate %d is NaN (grid %d): the wall vanished", q, i, m[i], c, g);
                            }
                        }
                    }
                    free_world(&w);
                }
            }
        }
        free(m_none);
        free(m_wall);
        free(m);
        free_world(&none);
        free_world(&w0);
    }
    free(x);
}

/* Non-finite parameter values: any documented code, in bounded time, no access out of bounds. */
static void test_nonfinite_params(void)
{
    const double bad[] = {NAN, INFINITY, -INFINITY, DBL_MAX};
    int q, fn, p, k;
    double *x = random_state();
    for (q = 0; q < NM; ++q) {
        for (p = 0; p < NP; ++p) {
            for (k = 0; k < 4; ++k) {
                world w = make_world(6, 1);
                w.params[p] = bad[k];
                for (fn = 0; fn < FN_COUNT; ++fn) {
                    const int rc = call_fn(fn, q, x, 0.3, &w.env);
                    CHECK(documented(fn, rc), "%s(mode %d, param %d = %g) returned %d", FN_NAME[fn], q, p, bad[k], rc);
                }
                free_world(&w);
            }
        }
    }
    free(x);
}

static void test_nonfinite_state(void)
{
    world w = make_world(10, 1);
    const double bad[] = {NAN, -NAN, INFINITY, -INFINITY};
    int q, fn, i, k;
    for (q = 0; q < NM; ++q) {
        for (fn = 0; fn < FN_COUNT; ++fn) {
            for (i = 0; i < NS; ++i) {
                for (k = 0; k < 4; ++k) {
                    double *x = random_state();
                    x[i] = bad[k];
                    EXPECT(call_fn(fn, q, x, 0.5, &w.env), E_NONFINITE, "%s(mode %d, x[%d] = %g)", FN_NAME[fn], q, i,
                           bad[k]);
                    free(x);
                }
            }
        }
        /* the target of a transition and the forced mode of a search see the same check */
        {
            double *x = random_state(), *out = dalloc(NS);
            trace_t *b = (trace_t *)xmalloc(sizeof(trace_t));
            opts_t o = default_opts();
            x[NS - 1] = NAN;
            EXPECT(F(_transition)(q, (q + 1) % NM, x, &w.env, out), E_NONFINITE, "transition(%d -> other, NaN)", q);
            EXPECT(F(_search)(q, (q + 1) % NM, x, &w.env, &o, &the_ws, b), E_NONFINITE, "search(forced, NaN)");
            free(x);
            free(out);
            free(b);
        }
    }
    free_world(&w);
}

static void test_bad_times(void)
{
    world w = make_world(10, 1);
    const double nonfinite[] = {NAN, -NAN, INFINITY, -INFINITY};
    const double negative[] = {-1.0, -1e-300, -4.9e-324, -DBL_MAX, -1e6};
    const double huge[] = {1.0000001e6, 1e7, 1e12, 1e300, DBL_MAX};
    int q, fn, k;
    double *x = random_state();
    for (q = 0; q < NM; ++q) {
        for (fn = 0; fn < FN_COUNT; ++fn) {
            if (!fn_has_time(fn)) continue;
            for (k = 0; k < 4; ++k) {
                EXPECT(call_fn(fn, q, x, nonfinite[k], &w.env), E_NONFINITE, "%s(mode %d, t %g)", FN_NAME[fn], q,
                       nonfinite[k]);
            }
            for (k = 0; k < 5; ++k) {
                EXPECT(call_fn(fn, q, x, negative[k], &w.env), E_ARG, "%s(mode %d, t %g)", FN_NAME[fn], q,
                       negative[k]);
            }
            for (k = 0; k < 5; ++k) {
                EXPECT(call_fn(fn, q, x, huge[k], &w.env), E_ARG, "%s(mode %d, t %g)", FN_NAME[fn], q, huge[k]);
            }
            {
                const int rc = call_fn(fn, q, x, -0.0, &w.env);
                CHECK(success_code(fn, rc), "%s(mode %d, t -0) returned %d %s", FN_NAME[fn], q, rc, rc_name(rc));
            }
        }
    }
    free(x);
    free_world(&w);
}

/* Long dwells: T_LIMIT = 1e6 s, the longest a closed-form model accepts (a model integrated by
 * RK4 accepts fewer and must then refuse with ERR_ARG), and 5e3 s, which RK4 models accept too.
 * Both finish in bounded time (the watchdog). */
static void test_huge_valid_times(void)
{
    world w = make_world(10, 1);
    const double ts[] = {1e6, 5e3};
    int q, k;
    double *x = random_state();
    for (q = 0; q < NM; ++q) {
        for (k = 0; k < 2; ++k) {
            double *out = dalloc(NS), J = 0.0, th = 0.0;
            int wh = 0, rc;
            rc = F(_flow)(q, x, ts[k], &w.env, out);
            CHECK(rc == OK || rc == E_ARG, "flow(mode %d, t %g) returned %d %s", q, ts[k], rc, rc_name(rc));
            rc = F(_time_to_violation)(q, x, ts[k], &w.env, &th, &wh);
            CHECK(rc == OK || rc == UNRESOLVED || rc == E_ARG, "time_to_violation(mode %d, t %g) returned %d %s", q,
                  ts[k], rc, rc_name(rc));
            if (rc == OK || rc == UNRESOLVED) {
                CHECK(th >= 0.0 && th <= ts[k], "time_to_violation(mode %d, t %g): t_hit %g", q, ts[k], th);
            }
            rc = F(_segment_cost)(q, x, ts[k], &w.env, &J);
            CHECK(rc == OK || rc == E_ARG, "segment_cost(mode %d, t %g) returned %d %s", q, ts[k], rc, rc_name(rc));
            free(out);
        }
    }
    free(x);
    free_world(&w);
}

static void test_bad_modes(void)
{
    world w = make_world(10, 1);
    const int bad[] = {-1, NM, NM + 7, INT_MIN, INT_MAX};
    int k, fn, q;
    double *x = random_state(), *out = dalloc(NS);
    for (k = 0; k < 5; ++k) {
        for (fn = 0; fn < FN_COUNT; ++fn) {
            EXPECT(call_fn(fn, bad[k], x, 0.5, &w.env), E_MODE, "%s(mode %d)", FN_NAME[fn], bad[k]);
        }
        for (q = 0; q < NM; ++q) {
            EXPECT(F(_transition)(q, bad[k], x, &w.env, out), E_MODE, "transition(%d -> %d)", q, bad[k]);
            EXPECT(F(_transition)(bad[k], q, x, &w.env, out), E_MODE, "transition(%d -> %d)", bad[k], q);
        }
    }
    /* bad forced modes of the search (-1 means none) */
    {
        const int forced[] = {-2, NM, INT_MIN, INT_MAX};
        opts_t o = default_opts();
        trace_t *b = (trace_t *)xmalloc(sizeof(trace_t));
        for (q = 0; q < NM; ++q) {
            for (k = 0; k < 4; ++k) {
                EXPECT2(F(_search)(q, forced[k], x, &w.env, &o, &the_ws, b), E_ARG, E_MODE, "search(mode %d, forced %d)", q,
                        forced[k]);
            }
        }
        free(b);
    }
    free(x);
    free(out);
    free_world(&w);
}

static void test_bad_search_opts(void)
{
    world w = make_world(10, 1);
    double *x = random_state();
    int q, c;
    for (q = 0; q < NM; ++q) {
        for (c = 0; c < 22; ++c) {
            opts_t o = default_opts();
            trace_t *b = (trace_t *)xmalloc(sizeof(trace_t));
            const char *what = "";
            switch (c) {
            case 0: what = "t_min 0"; o.t_min = 0.0; break;
            case 1: what = "t_min -0.1"; o.t_min = -0.1; break;
            case 2: what = "t_min NaN"; o.t_min = NAN; break;
            case 3: what = "t_min -0"; o.t_min = -0.0; break;
            case 4: what = "t_min inf"; o.t_min = INFINITY; o.t_max = INFINITY; break;
            case 5: what = "t_max < t_min"; o.t_max = 0.1; break;
            case 6: what = "t_max NaN"; o.t_max = NAN; break;
            case 7: what = "t_max inf"; o.t_max = INFINITY; break;
            case 8: what = "horizon 0"; o.horizon = 0.0; break;
            case 9: what = "horizon -1"; o.horizon = -1.0; break;
            case 10: what = "horizon NaN"; o.horizon = NAN; break;
            case 11: what = "horizon inf"; o.horizon = INFINITY; break;
            case 12: what = "horizon / t_min = MAX_SEGMENTS"; o.horizon = o.t_min * MSEG; break;
            case 13: what = "horizon / t_min = 1e6"; o.horizon = 1e5; o.t_min = 0.1; o.t_max = 0.4; break;
            case 14: what = "tiny t_min"; o.t_min = 4.9e-324; break;
            case 15: what = "max_nodes 0"; o.max_nodes = 0; break;
            case 16: what = "max_nodes -1"; o.max_nodes = -1; break;
            case 17: what = "max_nodes LONG_MIN"; o.max_nodes = LONG_MIN; break;
            case 18: what = "t_max NaN, t_min NaN"; o.t_min = NAN; o.t_max = NAN; break;
            case 19: what = "horizon -inf"; o.horizon = -INFINITY; break;
            case 20: what = "t_min -inf"; o.t_min = -INFINITY; break;
            default: what = "all NaN"; o.t_min = o.t_max = o.horizon = NAN; break;
            }
            EXPECT(F(_search)(q, -1, x, &w.env, &o, &the_ws, b), E_ARG, "search(mode %d, %s)", q, what);
            free(b);
        }
    }
    free(x);
    free_world(&w);
}

/* Dwell bounds far beyond the longest dwell the other kernels accept (T_LIMIT = 1e6 s). The
 * search must refuse them (ERR_ARG) rather than integrate for ages or overflow a step count. */
static void test_huge_search_times(void)
{
    world w = make_world(10, 1);
    double *x = random_state();
    int q, c;
    for (q = 0; q < NM; ++q) {
        for (c = 0; c < 3; ++c) {
            opts_t o = default_opts();
            trace_t *b = (trace_t *)xmalloc(sizeof(trace_t));
            const char *what = "";
            o.max_nodes = 2;
            switch (c) {
            case 0: what = "t_min = t_max = horizon = 1e300"; o.t_min = o.t_max = o.horizon = 1e300; break;
            case 1: what = "t_min = t_max = 1e7, horizon 1e8"; o.t_min = o.t_max = 1e7; o.horizon = 1e8; break;
            default: what = "t_max DBL_MAX, horizon 1e300"; o.t_min = 1e299; o.t_max = DBL_MAX; o.horizon = 1e300; break;
            }
            EXPECT(F(_search)(q, -1, x, &w.env, &o, &the_ws, b), E_ARG, "search(mode %d, %s)", q, what);
            free(b);
        }
    }
    free(x);
    free_world(&w);
}

/* ---------------------------------------------------------------------------------------------
 * Driver: each group in a child process with a watchdog */
typedef struct {
    const char *name;
    void (*run)(void);
} group_t;

static const group_t GROUPS[] = {
    {"constants", test_constants},
    {"valid_flow", test_valid_flow},
    {"valid_margins", test_valid_margins},
    {"valid_time_to_violation", test_valid_time_to_violation},
    {"valid_segment_cost", test_valid_segment_cost},
    {"valid_transition", test_valid_transition},
    {"valid_search", test_valid_search},
    {"controller", test_controller},
    {"batch", test_batch},
    {"null_pointers", test_null_pointers},
    {"bad_env", test_bad_env},
    {"bad_grid", test_bad_grid},
    {"grid_overflow", test_grid_overflow},
    {"grid_bad_index", test_grid_bad_index},
    {"grid_bad_sweep", test_grid_bad_sweep},
    {"far_pose", test_far_pose},
    {"nonfinite_state", test_nonfinite_state},
    {"nonfinite_walls", test_nonfinite_walls},
    {"nonfinite_params", test_nonfinite_params},
    {"bad_times", test_bad_times},
    {"huge_valid_times", test_huge_valid_times},
    {"bad_modes", test_bad_modes},
    {"bad_search_opts", test_bad_search_opts},
    {"huge_search_times", test_huge_search_times},
    {"degenerate_margins", test_degenerate_margins},
    {"degenerate_sweeps", test_degenerate_sweeps},
};
#define N_GROUPS ((int)(sizeof GROUPS / sizeof GROUPS[0]))

static int run_group(const group_t *g, unsigned long long seed, unsigned watchdog)
{
    int fd[2], status = 0;
    long counts[2] = {0, 0};
    pid_t pid;
    fflush(stdout);
    if (pipe(fd) != 0) {
        perror("pipe");
        exit(2);
    }
    pid = fork();
    if (pid < 0) {
        perror("fork");
        exit(2);
    }
    if (pid == 0) {
        close(fd[0]);
        alarm(watchdog);  /* default action of SIGALRM: terminate, seen by the parent */
        group = g->name;
        n_pass = 0;
        n_fail = 0;
        rng_state = seed ^ (0x100000001b3ULL * (unsigned long long)(g - GROUPS + 1));
        g->run();
        counts[0] = n_pass;
        counts[1] = n_fail;
        fflush(stdout);
        if (write(fd[1], counts, sizeof counts) != (ssize_t)sizeof counts) {
            _exit(3);
        }
        _exit(0);
    }
    close(fd[1]);
    {
        ssize_t got = 0, r;
        while (got < (ssize_t)sizeof counts
               && (r = read(fd[0], (char *)counts + got, sizeof counts - (size_t)got)) > 0) {
            got += r;
        }
        close(fd[0]);
        if (waitpid(pid, &status, 0) < 0) {
            perror("waitpid");
            exit(2);
        }
        if (got != (ssize_t)sizeof counts || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
            if (WIFSIGNALED(status) && WTERMSIG(status) == SIGALRM) {
                printf("FAIL %s [%s] did not finish within %u s (endless loop?)\n", model_name, g->name, watchdog);
            } else if (WIFSIGNALED(status)) {
                printf("FAIL %s [%s] crashed with signal %d\n", model_name, g->name, WTERMSIG(status));
            } else {
                printf("FAIL %s [%s] aborted with exit status %d (sanitizer report above)\n", model_name, g->name,
                       WIFEXITED(status) ? WEXITSTATUS(status) : -1);
            }
            n_pass += (got == (ssize_t)sizeof counts) ? counts[0] : 0;
            n_fail += 1;
            return 1;
        }
    }
    n_pass += counts[0];
    n_fail += counts[1];
    if (verbose || counts[1] > 0) {
        printf("%-5s %s [%s] %ld passed, %ld failed\n", counts[1] ? "FAIL" : "ok", model_name, g->name, counts[0],
               counts[1]);
    }
    return counts[1] > 0;
}

int main(int argc, char **argv)
{
    unsigned long long seed = 20240505ULL;
    unsigned watchdog = 20;
    int i, j, selected = 0, ran = 0;
    int chosen[64] = {0};
    for (i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "-v") == 0) {
            verbose = 1;
        } else if (strcmp(argv[i], "-s") == 0 && i + 1 < argc) {
            seed = strtoull(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "-w") == 0 && i + 1 < argc) {
            watchdog = (unsigned)strtoul(argv[++i], NULL, 10);
        } else if (strcmp(argv[i], "-l") == 0) {
            for (j = 0; j < N_GROUPS; ++j) puts(GROUPS[j].name);
            return 0;
        } else {
            for (j = 0; j < N_GROUPS; ++j) {
                if (strcmp(argv[i], GROUPS[j].name) == 0) break;
            }
            if (j == N_GROUPS) {
                fprintf(stderr, "unknown group %s (-l lists them)\n", argv[i]);
                return 2;
            }
            chosen[j] = 1;
            selected = 1;
        }
    }
    for (j = 0; j < N_GROUPS; ++j) {
        if (!selected || chosen[j]) {
            run_group(&GROUPS[j], seed, watchdog);
            ran++;
        }
    }
    printf("%s: %d groups, %ld passed, %ld failed\n", model_name, ran, n_pass, n_fail);
    return n_fail > 0 ? 1 : 0;
}
