/* hg_fields.h: the cost-to-go fields of an exploring run, shortest path lengths to the goal over
 * the walls seen so far (hybridgen/world/explore.py, hybridgen/world/heading.py).
 *
 * Fixed C shipped with hybridgen (not emitted per model). C99, only <math.h>; every array belongs
 * to the caller: no allocation, no globals. Distances are metres; HUGE_VAL means unreachable.
 */
#ifndef HG_FIELDS_H
#define HG_FIELDS_H

/* How the body fits at a pose of the lattice: not at all (it covers a wall), tight (it fits, not its
 * margin) or free (with its margin). */
#define HG_FIT_NONE 0
#define HG_FIT_TIGHT 1
#define HG_FIT_FREE 2

/* The heading lattice: k heading bins over a full turn, a window of wx x wy cells, and per heading
 * bin q the `moves` forward motion primitives move_*[q * moves + m]: the end cell (i + di, j + dj),
 * the end heading bin (q + dq) mod k with dq in {-1, 0, 1}, and the length (m). Reverse drives the
 * same primitives backwards; a change of direction (the stop between them) costs `cusp` (m). A move
 * into or out of a tight pose, or a stop at one, costs `squeeze` times as much (0: none). */
typedef struct {
    int k, wx, wy, moves;
    const int *move_di, *move_dj, *move_dq;
    const double *move_len;
    double cusp;
    double squeeze;
} hg_lattice;

/* 8-neighbour Dijkstra on an nx x ny grid (cell (i, j) at i * ny + j, step h m) from `source`:
 * dist[c] = min over paths of the sum over steps a -> b of h |(di, dj)| (penalty[a] + penalty[b]) / 2,
 * through cells not `hard`, a diagonal step only where both cells beside it are not hard either.
 * heap, slot: n ints and key n doubles of scratch. Gives the number of cells reached. */
int hg_grid_field(int nx, int ny, double h, const unsigned char *hard, const double *penalty, int source,
                  double *dist, int *heap, int *slot, double *key);

/* Dijkstra backwards over the lattice's poses (d, q, i, j) at ((d * k + q) * wx + i) * wy + j,
 * d = 0 driving forward, 1 in reverse, fit[(q * wx + i) * wy + j] how the body fits (HG_FIT_*):
 *   V(0, q, a) = min(len + V(0, q + dq, a + (di, dj)), cusp + V(1, q, a))
 *   V(1, q + dq, a + (di, dj)) = min(len + V(1, q, a), ...), and V(1, p) <= cusp + V(0, p),
 * over moves between free poses, and the same times `squeeze` into, out of and at tight poses,
 * none where the body does not fit. dist holds on entry the seeds (the distance on to the goal at
 * a goal pose, the (x, y) cost-to-go at a border pose, HUGE_VAL elsewhere; seeds where the body
 * does not fit are dropped) and on return the field. heap, slot: 2 k wx wy ints and key 2 k wx
 * wy doubles of scratch. Gives the number of poses reached. */
int hg_lattice_field(const hg_lattice *lattice, const unsigned char *fit, double *dist, int *heap, int *slot,
                     double *key);

#endif
