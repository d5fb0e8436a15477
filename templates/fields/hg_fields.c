/* hg_fields.c: Dijkstra's shortest paths for the cost-to-go fields (declared in hg_fields.h). */
#include <math.h>

#include "hg_fields.h"

#define HG_UNQUEUED (-1) /* slot[] of a node never queued */
#define HG_SETTLED (-2)  /* slot[] of a node whose distance is final */

/* A binary min-heap of node indices, heap[] with their distances key[] beside them (read without
 * a detour through dist[]); slot[v] is v's place in it. */
typedef struct {
    int *heap, *slot;
    double *key;
    int size;
} hg_queue;

/* put v with distance d at place i of the heap */
static void queue_place(hg_queue *q, int i, int v, double d)
{
    q->heap[i] = v;
    q->key[i] = d;
    q->slot[v] = i;
}

/* move v (distance d, its place now i) up past every parent farther than d */
static void queue_up(hg_queue *q, int i, int v, double d)
{
    while (i > 0) {
        int parent = (i - 1) / 2;
        if (q->key[parent] <= d) {
            break;
        }
        queue_place(q, i, q->heap[parent], q->key[parent]);
        i = parent;
    }
    queue_place(q, i, v, d);
}

/* dist[v] = d when that is shorter (v not settled): v enters the heap or moves up in it */
static void queue_lower(hg_queue *q, double *dist, int v, double d)
{
    if (q->slot[v] == HG_SETTLED || !(d < dist[v])) {
        return;
    }
    dist[v] = d;
    if (q->slot[v] == HG_UNQUEUED) {
        q->size++;
        queue_up(q, q->size - 1, v, d);
    } else {
        queue_up(q, q->slot[v], v, d);
    }
}

/* take the nearest node out of the heap and settle it: the last entry sinks from the top below
 * every nearer child */
static int queue_pop(hg_queue *q)
{
    int top = q->heap[0], i = 0, v;
    double d;
    q->size--;
    v = q->heap[q->size];
    d = q->key[q->size];
    for (;;) {
        int child = 2 * i + 1;
        if (child >= q->size) {
            break;
        }
        if (child + 1 < q->size && q->key[child + 1] < q->key[child]) {
            child++;
        }
        if (d <= q->key[child]) {
            break;
        }
        queue_place(q, i, q->heap[child], q->key[child]);
        i = child;
    }
    if (q->size > 0) {
        queue_place(q, i, v, d);
    }
    q->slot[top] = HG_SETTLED;
    return top;
}

int hg_grid_field(int nx, int ny, double h, const unsigned char *hard, const double *penalty, int source,
                  double *dist, int *heap, int *slot, double *key)
{
    static const int di[8] = {1, -1, 0, 0, 1, 1, -1, -1};
    static const int dj[8] = {0, 0, 1, -1, 1, -1, 1, -1};
    hg_queue q;
    int n = nx * ny, reached = 0, c;
    for (c = 0; c < n; c++) {
        dist[c] = HUGE_VAL;
        slot[c] = HG_UNQUEUED;
    }
    q.heap = heap;
    q.slot = slot;
    q.key = key;
    q.size = 0;
    if (source < 0 || source >= n) {
        return 0;
    }
    queue_lower(&q, dist, source, 0.0);
    while (q.size > 0) {
        int a = queue_pop(&q), i = a / ny, j = a % ny, m;
        reached++;
        if (hard[a]) {
            continue; /* a source on a wall: nothing leads out of it */
        }
        for (m = 0; m < 8; m++) {
            int bi = i + di[m], bj = j + dj[m], b = bi * ny + bj;
            double step;
            if (bi < 0 || bi >= nx || bj < 0 || bj >= ny || hard[b]) {
                continue;
            }
            if (di[m] != 0 && dj[m] != 0 && (hard[i * ny + bj] || hard[bi * ny + j])) {
                continue; /* no squeezing diagonally between two wall cells */
            }
            step = (di[m] != 0 && dj[m] != 0) ? h * sqrt(2.0) : h;
            queue_lower(&q, dist, b, dist[a] + step * 0.5 * (penalty[a] + penalty[b]));
        }
    }
    return reached;
}

/* the heading bin q mod k, for q in [-k, 2k) */
static int wrap_bin(int q, int k)
{
    return q < 0 ? q + k : (q >= k ? q - k : q);
}

/* the cost factor of a move from a pose to another, by how the body fits at each (HG_FIT_*): 1
 * between free poses, `squeeze` where either is tight, 0 (no move) where the body does not fit */
static double move_factor(int from, int to, double squeeze)
{
    if (from == HG_FIT_NONE || to == HG_FIT_NONE) {
        return 0.0;
    }
    return from == HG_FIT_FREE && to == HG_FIT_FREE ? 1.0 : squeeze;
}

int hg_lattice_field(const hg_lattice *lattice, const unsigned char *fit, double *dist, int *heap, int *slot,
                     double *key)
{
    const int k = lattice->k, wx = lattice->wx, wy = lattice->wy, moves = lattice->moves;
    const int cells = wx * wy, layer = k * cells, n = 2 * layer;
    hg_queue q;
    int reached = 0, v;
    q.heap = heap;
    q.slot = slot;
    q.key = key;
    q.size = 0;
    for (v = 0; v < n; v++) {
        slot[v] = HG_UNQUEUED;
    }
    for (v = 0; v < n; v++) {
        if (fit[v % layer] == HG_FIT_NONE) {
            dist[v] = HUGE_VAL;
        } else if (dist[v] < HUGE_VAL) {
            double seed = dist[v];
            dist[v] = HUGE_VAL;
            queue_lower(&q, dist, v, seed);
        }
    }
    while (q.size > 0) {
        int u = queue_pop(&q), d = u >= layer, rest = u - d * layer, e = rest / cells, cell = rest - e * cells;
        int i = cell / wy, j = cell - i * wy, here = fit[rest], dq, m;
        double stop = move_factor(here, here, lattice->squeeze);
        reached++;
        /* a stop between the directions: V(1 - d, q, a) <= cusp + V(d, q, a) (times squeeze where tight) */
        if (stop > 0.0) {
            queue_lower(&q, dist, (1 - d) * layer + rest, dist[u] + lattice->cusp * stop);
        }
        if (d == 0) {
            /* u = (0, e, b): every forward move (q, a) -> (e, b) with q = e - dq leads here */
            for (dq = -1; dq <= 1; dq++) {
                int from = wrap_bin(e - dq, k);
                for (m = 0; m < moves; m++) {
                    int s = from * moves + m, ai, aj;
                    double factor;
                    if (lattice->move_dq[s] != dq) {
                        continue;
                    }
                    ai = i - lattice->move_di[s];
                    aj = j - lattice->move_dj[s];
                    if (ai < 0 || ai >= wx || aj < 0 || aj >= wy) {
                        continue;
                    }
                    factor = move_factor(fit[from * cells + ai * wy + aj], here, lattice->squeeze);
                    if (factor > 0.0) {
                        queue_lower(&q, dist, from * cells + ai * wy + aj, dist[u] + factor * lattice->move_len[s]);
                    }
                }
            }
        } else {
            /* u = (1, e, a): reversing along a move of e from (e, a) to (e + dq, b) leads back here */
            for (m = 0; m < moves; m++) {
                int s = e * moves + m, to = wrap_bin(e + lattice->move_dq[s], k);
                int bi = i + lattice->move_di[s], bj = j + lattice->move_dj[s];
                double factor;
                if (bi < 0 || bi >= wx || bj < 0 || bj >= wy) {
                    continue;
                }
                factor = move_factor(fit[to * cells + bi * wy + bj], here, lattice->squeeze);
                if (factor > 0.0) {
                    queue_lower(&q, dist, layer + to * cells + bi * wy + bj, dist[u] + factor * lattice->move_len[s]);
                }
            }
        }
    }
    return reached;
}
