/* The cost-to-go fields' C (templates/fields/hg_fields.c) under AddressSanitizer and UBSan:
 * every distance against a plain O(n^2) Dijkstra written here on the same edges (no heap), on
 * seeded random grids and lattices, windows as small as one cell, moves reaching out of the
 * window, a source on a wall and out of range. Prints one line per failure; exit status 1 on any. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "hg_fields.h"

#define MAX_NODES 8192

static int failures = 0;
static unsigned long rng_state = 12345u;

static double uniform(void)
{
    rng_state = rng_state * 6364136223846793005ul + 1442695040888963407ul;
    return (double)((rng_state >> 11) & 0xFFFFFFul) / (double)0x1000000ul;
}

/* the reference: settle the nearest unsettled node, n times over */
static void slow_dijkstra(int n, const int *deg, int (*to)[12], double (*len)[12], double *dist)
{
    static unsigned char done[MAX_NODES];
    int v, round;
    for (v = 0; v < n; v++) {
        done[v] = 0;
    }
    for (round = 0; round < n; round++) {
        int best = -1, e;
        for (v = 0; v < n; v++) {
            if (!done[v] && dist[v] < HUGE_VAL && (best < 0 || dist[v] < dist[best])) {
                best = v;
            }
        }
        if (best < 0) {
            break;
        }
        done[best] = 1;
        for (e = 0; e < deg[best]; e++) {
            double d = dist[best] + len[best][e];
            if (d < dist[to[best][e]]) {
                dist[to[best][e]] = d;
            }
        }
    }
}

/* the reference's edges, listed by their start: at most 8 per cell, 4 per pose */
static int deg[MAX_NODES], to[MAX_NODES][12];
static double len[MAX_NODES][12];

/* add the edge v -> w of length l to the reference */
static void edge(int v, int w, double l)
{
    to[v][deg[v]] = w;
    len[v][deg[v]] = l;
    deg[v]++;
}

static void compare(const char *what, int trial, int n, const double *got, const double *want)
{
    int v;
    for (v = 0; v < n; v++) {
        int got_finite = got[v] < HUGE_VAL, want_finite = want[v] < HUGE_VAL;
        if (got_finite != want_finite ||
            (want_finite && !(fabs(got[v] - want[v]) <= 1e-12 * (1.0 + fabs(want[v]))))) {
            printf("FAIL %s trial %d node %d: got %.17g, want %.17g\n", what, trial, v, got[v], want[v]);
            failures++;
            return;
        }
    }
}

static void grid_trial(int trial, int nx, int ny, int source)
{
    static unsigned char hard[MAX_NODES];
    static double penalty[MAX_NODES], got[MAX_NODES], want[MAX_NODES], key[MAX_NODES];
    static int heap[MAX_NODES], slot[MAX_NODES];
    static const int di[8] = {1, -1, 0, 0, 1, 1, -1, -1}, dj[8] = {0, 0, 1, -1, 1, -1, 1, -1};
    int n = nx * ny, a, m, reached;
    for (a = 0; a < n; a++) {
        hard[a] = uniform() < 0.25;
        penalty[a] = uniform() < 0.3 ? 5.0 : 1.0;
        deg[a] = 0;
        want[a] = HUGE_VAL;
    }
    for (a = 0; a < n; a++) {
        int i = a / ny, j = a % ny;
        for (m = 0; m < 8 && !hard[a]; m++) {
            int bi = i + di[m], bj = j + dj[m];
            if (bi < 0 || bi >= nx || bj < 0 || bj >= ny || hard[bi * ny + bj]) {
                continue;
            }
            if (di[m] && dj[m] && (hard[i * ny + bj] || hard[bi * ny + j])) {
                continue;
            }
            edge(a, bi * ny + bj, 0.1 * sqrt((double)(di[m] * di[m] + dj[m] * dj[m])) * 0.5 *
                 (penalty[a] + penalty[bi * ny + bj]));
        }
    }
    reached = hg_grid_field(nx, ny, 0.1, hard, penalty, source, got, heap, slot, key);
    if (source >= 0 && source < n) {
        want[source] = 0.0;
        slow_dijkstra(n, deg, to, len, want);
    } else if (reached != 0) {
        printf("FAIL grid trial %d: a source out of range reached %d cells\n", trial, reached);
        failures++;
    }
    compare("grid", trial, n, got, want);
}

/* the cost factor of a move from a pose that fits `from` to one that fits `to` (hg_fields.h) */
static double factor(int from, int to, double squeeze)
{
    if (from == HG_FIT_NONE || to == HG_FIT_NONE) {
        return 0.0;
    }
    return (from == HG_FIT_TIGHT || to == HG_FIT_TIGHT) ? squeeze : 1.0;
}

/* add the edge v -> w of length l times f to the reference, when f is not 0 (no move) */
static void edge_if(int v, int w, double l, double f)
{
    if (f > 0.0) {
        edge(v, w, l * f);
    }
}

static void lattice_trial(int trial, int k, int wx, int wy, double cusp, double squeeze)
{
    static unsigned char fit[MAX_NODES];
    static double got[MAX_NODES], want[MAX_NODES], key[MAX_NODES], mlen[64];
    static int heap[MAX_NODES], slot[MAX_NODES], mdi[64], mdj[64], mdq[64];
    const int moves = 3, cells = wx * wy, layer = k * cells, n = 2 * layer;
    int q, m, v, i, j, d;
    for (q = 0; q < k; q++) {
        for (m = 0; m < moves; m++) {
            mdi[q * moves + m] = (int)(uniform() * 7.0) - 3;
            mdj[q * moves + m] = (int)(uniform() * 7.0) - 3;
            mdq[q * moves + m] = m - 1;
            mlen[q * moves + m] = 0.1 + 0.4 * uniform();
        }
    }
    for (v = 0; v < layer; v++) {
        double r = uniform();
        fit[v] = r < 0.1 ? HG_FIT_NONE : (r < 0.3 ? HG_FIT_TIGHT : HG_FIT_FREE);
    }
    for (v = 0; v < n; v++) {
        deg[v] = 0;
        got[v] = uniform() < 0.03 ? 3.0 * uniform() : HUGE_VAL;
        want[v] = fit[v % layer] != HG_FIT_NONE ? got[v] : HUGE_VAL;
    }
    /* the edges as Dijkstra from the goal runs them: end pose -> start pose */
    for (q = 0; q < k; q++) {
        for (m = 0; m < moves; m++) {
            int s = q * moves + m, e = ((q + mdq[s]) % k + k) % k;
            for (i = 0; i < wx; i++) {
                for (j = 0; j < wy; j++) {
                    int bi = i + mdi[s], bj = j + mdj[s], a = q * cells + i * wy + j, b;
                    if (bi < 0 || bi >= wx || bj < 0 || bj >= wy) {
                        continue;
                    }
                    b = e * cells + bi * wy + bj;
                    edge_if(b, a, mlen[s], factor(fit[a], fit[b], squeeze));                  /* forward (q, a) -> (e, b) */
                    edge_if(layer + a, layer + b, mlen[s], factor(fit[b], fit[a], squeeze));  /* reverse (e, b) -> (q, a) */
                }
            }
        }
    }
    for (v = 0; v < layer; v++) {
        for (d = 0; d < 2; d++) {
            edge_if(d * layer + v, (1 - d) * layer + v, cusp, factor(fit[v], fit[v], squeeze));
        }
    }
    slow_dijkstra(n, deg, to, len, want);
    {
        const hg_lattice lat = {k, wx, wy, moves, mdi, mdj, mdq, mlen, cusp, squeeze};
        hg_lattice_field(&lat, fit, got, heap, slot, key);
    }
    compare("lattice", trial, n, got, want);
}

int main(void)
{
    int trial;
    for (trial = 0; trial < 40; trial++) {
        int nx = 1 + (int)(uniform() * 40.0), ny = 1 + (int)(uniform() * 40.0);
        grid_trial(trial, nx, ny, (int)(uniform() * (double)(nx * ny)));
    }
    grid_trial(40, 5, 5, -1);
    grid_trial(41, 5, 5, 25);
    for (trial = 0; trial < 40; trial++) {
        int k = 1 + (int)(uniform() * 16.0), wx = 1 + (int)(uniform() * 14.0), wy = 1 + (int)(uniform() * 14.0);
        lattice_trial(trial, k, wx, wy, trial % 4 == 0 ? 0.0 : 0.5, trial % 3 == 0 ? 0.0 : 2.0);
    }
    if (failures == 0) {
        printf("ok: 42 grids, 40 lattices\n");
    }
    return failures != 0;
}
