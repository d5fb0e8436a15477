/*
 * hg_runtime.c -- the model-independent kernels of hybridgen: the body-vs-walls geometry, the
 * certified location of the first violation along a dwell, the search over restricted
 * H-predictive traces, and the argument checks of the public API. Part of hybridgen; the same for
 * every model. Do not compile it on its own: <name>.c includes it after describing its model (see
 * hg_runtime.h for what it must define first); every symbol here is static. hybridgen copies it
 * unchanged from templates/ into every generated/<name>/: edit templates/hg_runtime.c, not a copy.
 *
 * Conventions: a margin m >= 0 means its invariant holds (touching counts as holding); times are
 * seconds from the start of the dwell; functions return HG_OK (0), a positive note or a negative
 * HG_ERR_* code.
 */

#if HG_WITH_FIELD
/* One heading layer of env->field at (x, y): bilinear, clamped to the grid. */
static hg_real hg_field_layer(const hg_env *env, const hg_real *layer, hg_real x, hg_real y)
{
    hg_real fx, fy, ax, ay;
    int i, j;
    fx = hg_fmin(hg_fmax((x - env->field_x0) / env->field_h, HG_R(0.0)), (hg_real)(env->field_nx - 1));
    fy = hg_fmin(hg_fmax((y - env->field_y0) / env->field_h, HG_R(0.0)), (hg_real)(env->field_ny - 1));
    i = (int)hg_fmin(hg_floor(fx), (hg_real)(env->field_nx - 2));
    j = (int)hg_fmin(hg_floor(fy), (hg_real)(env->field_ny - 2));
    ax = fx - i;
    ay = fy - j;
    {
        const hg_real *f = layer + (size_t)i * env->field_ny + j;
        return (HG_R(1.0) - ax) * ((HG_R(1.0) - ay) * f[0] + ay * f[1])
               + ax * ((HG_R(1.0) - ay) * f[env->field_ny] + ay * f[env->field_ny + 1]);
    }
}

/* cost_to_go(x, y) and cost_to_go(x, y, theta): env->field at (x, y), and with field_nk > 1 heading
 * layers (layer k stands for theta = 2 pi k / field_nk) linear between the two layers either side of
 * theta, round the full turn; a field of one layer ignores theta. 0 without a field. */
static hg_real hg_field_value(const hg_env *env, hg_real x, hg_real y, hg_real theta)
{
    hg_real turns, ak;
    int k0;
    size_t layer;
    if (env->field == NULL) {
        return HG_R(0.0);
    }
    if (env->field_nk <= 1) {
        return hg_field_layer(env, env->field, x, y);
    }
    turns = theta / (HG_R(2.0) * HG_PI);
    turns -= hg_floor(turns);                      /* in [0, 1] (1 only by rounding) */
    ak = turns * (hg_real)env->field_nk;
    k0 = (int)hg_fmin(hg_floor(ak), (hg_real)(env->field_nk - 1));
    ak -= (hg_real)k0;
    layer = (size_t)env->field_nx * env->field_ny;
    return (HG_R(1.0) - ak) * hg_field_layer(env, env->field + (size_t)k0 * layer, x, y)
           + ak * hg_field_layer(env, env->field + (size_t)((k0 + 1) % env->field_nk) * layer, x, y);
}
#endif /* HG_WITH_FIELD */

#if HG_WITH_BODY
/* ------------------------------------------------------------------------------------------
 * Body vs walls. In the body frame (origin at the pose point, x along the heading) the body is
 * the rectangle [X_BACK, X_FRONT] x [Y_RIGHT, Y_LEFT], which the model's C defines.
 */

/* Signed area test: > 0 when C lies left of the line A -> B. */
static hg_real hg_orient(hg_real ax, hg_real ay, hg_real bx, hg_real by, hg_real cx, hg_real cy)
{
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

/* Is C inside the bounding box of the segment AB? */
static int hg_within(hg_real ax, hg_real ay, hg_real bx, hg_real by, hg_real cx, hg_real cy)
{
    return hg_fmin(ax, bx) <= cx && cx <= hg_fmax(ax, bx) && hg_fmin(ay, by) <= cy && cy <= hg_fmax(ay, by);
}

/* Do the closed segments AB and PQ meet? This is the linear system A + b (B - A) = P + a (Q - P),
 * solved by Cramer's rule: a = o(A,B,P) / (o(A,B,P) - o(A,B,Q)), b = o(P,Q,A) / (o(P,Q,A) - o(P,Q,B))
 * with o the orientation, so 0 < a, b < 1 exactly when the ends of each segment lie strictly on
 * both sides of the other's line. Where an orientation is 0 the segments meet only if that end
 * lies inside the other segment's extent: collinear segments meet where they overlap, a wall in
 * line with a side but beyond its end does not meet it, and a determinant of rounding noise never
 * decides. Each orientation of a point is computed on its own, so a wall through a corner is
 * seen by both sides that end there. */
static int hg_segments_meet(hg_real ax, hg_real ay, hg_real bx, hg_real by, hg_real px, hg_real py, hg_real qx, hg_real qy)
{
    const hg_real op = hg_orient(ax, ay, bx, by, px, py), oq = hg_orient(ax, ay, bx, by, qx, qy);
    const hg_real oa = hg_orient(px, py, qx, qy, ax, ay), ob = hg_orient(px, py, qx, qy, bx, by);
    if (((op > HG_R(0.0) && oq < HG_R(0.0)) || (op < HG_R(0.0) && oq > HG_R(0.0))) && ((oa > HG_R(0.0) && ob < HG_R(0.0)) || (oa < HG_R(0.0) && ob > HG_R(0.0)))) {
        return 1;
    }
    return (op == HG_R(0.0) && hg_within(ax, ay, bx, by, px, py)) || (oq == HG_R(0.0) && hg_within(ax, ay, bx, by, qx, qy))
           || (oa == HG_R(0.0) && hg_within(px, py, qx, qy, ax, ay)) || (ob == HG_R(0.0) && hg_within(px, py, qx, qy, bx, by));
}

/* Does the wall PQ meet a side of the body? The paper's four linear systems, wall vs side k from
 * corner k to corner k + 1 (counter-clockwise from the back right corner). */
static int hg_crosses_body(hg_real px, hg_real py, hg_real qx, hg_real qy)
{
    const hg_real cx[4] = {X_BACK, X_FRONT, X_FRONT, X_BACK};
    const hg_real cy[4] = {Y_RIGHT, Y_RIGHT, Y_LEFT, Y_LEFT};
    int k;
    for (k = 0; k < 4; ++k) {
        if (hg_segments_meet(cx[k], cy[k], cx[(k + 1) % 4], cy[(k + 1) % 4], px, py, qx, qy)) {
            return 1;
        }
    }
    return 0;
}

/* Euclidean distance from the point (px, py) to the body rectangle (0 inside), m. */
static hg_real hg_point_body_distance(hg_real px, hg_real py)
{
    const hg_real dx = hg_fmax(hg_fmax(X_BACK - px, px - X_FRONT), HG_R(0.0));
    const hg_real dy = hg_fmax(hg_fmax(Y_RIGHT - py, py - Y_LEFT), HG_R(0.0));
    return hg_sqrt(dx * dx + dy * dy);
}

/* The vector from the segment PQ's point nearest to C to C, m. */
static void hg_segment_gap(hg_real cx, hg_real cy, hg_real px, hg_real py, hg_real qx, hg_real qy, hg_real *gx, hg_real *gy)
{
    const hg_real ex = qx - px, ey = qy - py;
    const hg_real len2 = ex * ex + ey * ey;
    hg_real s = HG_R(0.0);
    if (len2 > HG_R(0.0)) {
        s = ((cx - px) * ex + (cy - py) * ey) / len2;
        s = hg_fmin(hg_fmax(s, HG_R(0.0)), HG_R(1.0));
    }
    *gx = cx - px - s * ex;
    *gy = cy - py - s * ey;
}

/* Euclidean distance from the point C to the segment PQ, m. */
static hg_real hg_point_segment_distance(hg_real cx, hg_real cy, hg_real px, hg_real py, hg_real qx, hg_real qy)
{
    hg_real gx, gy;
    hg_segment_gap(cx, cy, px, py, qx, qy, &gx, &gy);
    return hg_hypot(gx, gy);
}

/* 1 when the point C is farther than r (m, >= 0) from the segment PQ: squared distances, no root
 * (the in-reach test of every wall in every margin). */
static int hg_beyond(hg_real cx, hg_real cy, hg_real px, hg_real py, hg_real qx, hg_real qy, hg_real r)
{
    hg_real gx, gy;
    hg_segment_gap(cx, cy, px, py, qx, qy, &gx, &gy);
    return gx * gx + gy * gy > r * r;
}

/* Signed clearance between the body and the wall PQ given in the body frame, m.
 * Apart: the Euclidean distance, min(|P - body|, |Q - body|, |corner_k - PQ|) (between two
 * disjoint convex sets the closest pair includes a vertex). Overlapping: minus the smallest
 * overlap along the separating-axis candidates x, y and the wall normal. */
static hg_real hg_wall_margin(hg_real px, hg_real py, hg_real qx, hg_real qy)
{
    const hg_real inside_p = (px >= X_BACK && px <= X_FRONT && py >= Y_RIGHT && py <= Y_LEFT);
    const hg_real inside_q = (qx >= X_BACK && qx <= X_FRONT && qy >= Y_RIGHT && qy <= Y_LEFT);
    if (inside_p || inside_q || hg_crosses_body(px, py, qx, qy)) {
        const hg_real nx = py - qy, ny = qx - px;
        const hg_real len = hg_hypot(nx, ny);
        hg_real depth = hg_fmin(X_FRONT - hg_fmin(px, qx), hg_fmax(px, qx) - X_BACK);
        depth = hg_fmin(depth, hg_fmin(Y_LEFT - hg_fmin(py, qy), hg_fmax(py, qy) - Y_RIGHT));
        if (len > HG_R(0.0)) {
            const hg_real v = (px * nx + py * ny) / len;
            hg_real lo = INFINITY, hi = -INFINITY;
            const hg_real cxs[4] = {X_BACK, X_FRONT, X_FRONT, X_BACK};
            const hg_real cys[4] = {Y_RIGHT, Y_RIGHT, Y_LEFT, Y_LEFT};
            int k;
            for (k = 0; k < 4; ++k) {
                const hg_real w = (cxs[k] * nx + cys[k] * ny) / len;
                lo = hg_fmin(lo, w);
                hi = hg_fmax(hi, w);
            }
            depth = hg_fmin(depth, hg_fmin(hi - v, v - lo));
        }
        return -hg_fmax(depth, HG_R(0.0));
    }
    {
        hg_real d = hg_fmin(hg_point_body_distance(px, py), hg_point_body_distance(qx, qy));
        d = hg_fmin(d, hg_point_segment_distance(X_BACK, Y_RIGHT, px, py, qx, qy));
        d = hg_fmin(d, hg_point_segment_distance(X_FRONT, Y_RIGHT, px, py, qx, qy));
        d = hg_fmin(d, hg_point_segment_distance(X_FRONT, Y_LEFT, px, py, qx, qy));
        d = hg_fmin(d, hg_point_segment_distance(X_BACK, Y_LEFT, px, py, qx, qy));
        return d;
    }
}

/* Clearance to one wall w = (x1, y1, x2, y2) of a body posed at (x, y) with heading (c, s), or
 * cap when the wall is farther than cap from every body point. Touching: a clearance within
 * TOUCH_EPS (BODY_RADIUS + the largest |coordinate| of pose and wall) of 0 is rounding (of the
 * coordinates themselves, of the move into the body frame, of the clearance) and is exactly 0,
 * never -0. */
static hg_real hg_world_wall_margin(const hg_real *w, hg_real x, hg_real y, hg_real c, hg_real s, hg_real cap)
{
    const hg_real ax = w[0] - x, ay = w[1] - y, bx = w[2] - x, by = w[3] - y;
    const hg_real size = hg_fmax(hg_fmax(hg_fabs(x), hg_fabs(y)),
                             hg_fmax(hg_fmax(hg_fabs(w[0]), hg_fabs(w[1])), hg_fmax(hg_fabs(w[2]), hg_fabs(w[3]))));
    hg_real m;
    if (hg_beyond(x, y, w[0], w[1], w[2], w[3], BODY_RADIUS + cap)) {
        return cap;  /* no body point comes within cap of this wall */
    }
    m = hg_wall_margin(c * ax + s * ay, -s * ax + c * ay, c * bx + s * by, -s * bx + c * by);
    return (hg_fabs(m) <= TOUCH_EPS * (BODY_RADIUS + size)) ? HG_R(0.0) : m;
}

/* The walls of grid cell `cell`: items [*k0, *k1) of cell_walls. 0 when the grid lists an offset
 * outside [0, cell_start[nx * ny]]: the env is inconsistent and the caller answers as for a
 * collision, rather than read outside the caller's arrays. */
static int hg_cell_items(const hg_env *env, int cell, int *k0, int *k1)
{
    const int n_items = env->cell_start[env->grid_nx * env->grid_ny];
    *k0 = env->cell_start[cell];
    *k1 = env->cell_start[cell + 1];
    return *k0 >= 0 && *k1 <= n_items;
}

/* The wall that item k of the grid names, or NULL when it names none in [0, n_walls). */
static const hg_real *hg_cell_wall(const hg_env *env, int k)
{
    const int i = env->cell_walls[k];
    return (i >= 0 && i < env->n_walls) ? env->walls + 4 * i : NULL;
}

/* Distance (m) from the point (x, y) to grid cell (ix, iy) along one axis each: 0 inside. */
static hg_real hg_cell_gap(hg_real p, hg_real lo, hg_real size)
{
    return hg_fmax(hg_fmax(lo - p, p - (lo + size)), HG_R(0.0));
}

/* no_collision margin: min over walls of the signed clearance, clamped at env->clearance_cap,
 * minus env->safety. With a grid only the cells within reach of the clamp are visited, and of
 * those only the ones nearer the pose than BODY_RADIUS + max(best so far, 0): walls farther away
 * cannot lower the minimum, so the result equals brute force. */
static hg_real hg_body_margin(const hg_real *hg_x, const hg_env *env)
{
    const hg_real x = hg_x[POSE_X], y = hg_x[POSE_Y];
    const hg_real c = hg_cos(hg_x[POSE_THETA]), s = hg_sin(hg_x[POSE_THETA]);
    hg_real best = env->clearance_cap;
    int i;
    if (env->cell_start == NULL) {
        for (i = 0; i < env->n_walls; ++i) {
            best = hg_fmin(best, hg_world_wall_margin(env->walls + 4 * i, x, y, c, s, best));
        }
    } else {
        /* cell range in doubles first: a far pose must not overflow the int cast */
        const hg_real reach = BODY_RADIUS + env->clearance_cap;
        const hg_real inv = HG_R(1.0) / env->grid_cell;
        const hg_real fx0 = hg_fmax(hg_floor((x - reach - env->grid_x0) * inv), HG_R(0.0));
        const hg_real fx1 = hg_fmin(hg_floor((x + reach - env->grid_x0) * inv), (hg_real)(env->grid_nx - 1));
        const hg_real fy0 = hg_fmax(hg_floor((y - reach - env->grid_y0) * inv), HG_R(0.0));
        const hg_real fy1 = hg_fmin(hg_floor((y + reach - env->grid_y0) * inv), (hg_real)(env->grid_ny - 1));
        if (fx0 <= fx1 && fy0 <= fy1) {
            const int ix0 = (int)fx0, ix1 = (int)fx1, iy0 = (int)fy0, iy1 = (int)fy1;
            int ix, iy, k;
            for (iy = iy0; iy <= iy1; ++iy) {
                const hg_real gy = hg_cell_gap(y, env->grid_y0 + iy * env->grid_cell, env->grid_cell);
                for (ix = ix0; ix <= ix1; ++ix) {
                    const hg_real gx = hg_cell_gap(x, env->grid_x0 + ix * env->grid_cell, env->grid_cell);
                    const hg_real r = BODY_RADIUS + hg_fmax(best, HG_R(0.0));
                    int k0, k1;
                    if (gx * gx + gy * gy > r * r) {
                        continue;  /* no point of the cell is within reach */
                    }
                    if (!hg_cell_items(env, iy * env->grid_nx + ix, &k0, &k1)) {
                        return NAN;  /* counts as violated */
                    }
                    for (k = k0; k < k1; ++k) {
                        const hg_real *w = hg_cell_wall(env, k);
                        if (w == NULL) {
                            return NAN;
                        }
                        best = hg_fmin(best, hg_world_wall_margin(w, x, y, c, s, best));
                    }
                }
            }
        }
    }
    return best - env->safety;
}

/* Euclidean distance between the wall PQ and the convex polygon (hx, hy)[0 .. n), listed
 * counter-clockwise; 0 when they meet. */
static hg_real hg_wall_polygon_distance(const hg_real *w, const hg_real *hx, const hg_real *hy, int n)
{
    hg_real d = INFINITY;
    int i, inside_p = 1, inside_q = 1;
    for (i = 0; i < n; ++i) {
        const int j = (i + 1) % n;
        if (hg_segments_meet(hx[i], hy[i], hx[j], hy[j], w[0], w[1], w[2], w[3])) {
            return HG_R(0.0);  /* the wall crosses or touches edge i */
        }
        inside_p = inside_p && hg_orient(hx[i], hy[i], hx[j], hy[j], w[0], w[1]) >= HG_R(0.0);
        inside_q = inside_q && hg_orient(hx[i], hy[i], hx[j], hy[j], w[2], w[3]) >= HG_R(0.0);
        d = hg_fmin(d, hg_point_segment_distance(hx[i], hy[i], w[0], w[1], w[2], w[3]));
        d = hg_fmin(d, hg_point_segment_distance(w[0], w[1], hx[i], hy[i], hx[j], hy[j]));
        d = hg_fmin(d, hg_point_segment_distance(w[2], w[3], hx[i], hy[i], hx[j], hy[j]));
    }
    return (inside_p || inside_q) ? HG_R(0.0) : d;
}

/* Does the body stay clear of every wall (by env->safety) while it moves from pose xa to pose
 * xb, given that no body point strays more than `stray` metres from the straight-line blend of
 * its two positions? Every body position then lies in the convex hull of the body at xa and at
 * xb, widened by `stray`; the hull is the monotone chain of the eight corners. */
static int hg_sweep_is_clear(const hg_real *xa, const hg_real *xb, hg_real stray, const hg_env *env)
{
    const hg_real *poses[2];
    hg_real px[8], py[8], hx[16], hy[16];
    hg_real cx, cy, reach;
    int i, j, n = 0, lower;
    if (env->clearance_cap < env->safety) {
        return 0;  /* every margin is negative: nothing to certify */
    }
    poses[0] = xa;
    poses[1] = xb;
    for (i = 0; i < 2; ++i) {
        const hg_real x = poses[i][POSE_X], y = poses[i][POSE_Y];
        const hg_real c = hg_cos(poses[i][POSE_THETA]), s = hg_sin(poses[i][POSE_THETA]);
        const hg_real bx[4] = {X_BACK, X_FRONT, X_FRONT, X_BACK};
        const hg_real by[4] = {Y_RIGHT, Y_RIGHT, Y_LEFT, Y_LEFT};
        for (j = 0; j < 4; ++j) {
            px[4 * i + j] = x + c * bx[j] - s * by[j];
            py[4 * i + j] = y + s * bx[j] + c * by[j];
        }
    }
    for (i = 1; i < 8; ++i) {  /* insertion sort by x, then y */
        const hg_real tx = px[i], ty = py[i];
        for (j = i - 1; j >= 0 && (px[j] > tx || (px[j] == tx && py[j] > ty)); --j) {
            px[j + 1] = px[j];
            py[j + 1] = py[j];
        }
        px[j + 1] = tx;
        py[j + 1] = ty;
    }
    for (i = 0; i < 8; ++i) {  /* lower hull */
        while (n >= 2 && hg_orient(hx[n - 2], hy[n - 2], hx[n - 1], hy[n - 1], px[i], py[i]) <= HG_R(0.0)) --n;
        hx[n] = px[i];
        hy[n] = py[i];
        ++n;
    }
    lower = n + 1;
    for (i = 6; i >= 0; --i) {  /* upper hull */
        while (n >= lower && hg_orient(hx[n - 2], hy[n - 2], hx[n - 1], hy[n - 1], px[i], py[i]) <= HG_R(0.0)) --n;
        hx[n] = px[i];
        hy[n] = py[i];
        ++n;
    }
    n -= 1;  /* the last point repeats the first */
    cx = HG_R(0.5) * (xa[POSE_X] + xb[POSE_X]);
    cy = HG_R(0.5) * (xa[POSE_Y] + xb[POSE_Y]);
    reach = BODY_RADIUS + HG_R(0.5) * hg_hypot(xb[POSE_X] - xa[POSE_X],
                                      xb[POSE_Y] - xa[POSE_Y]);
    {
        const hg_real need = stray + env->safety;
        const hg_real far = reach + need;  /* walls beyond this distance of (cx, cy) are clear */
        if (env->cell_start == NULL) {
            for (i = 0; i < env->n_walls; ++i) {
                const hg_real *w = env->walls + 4 * i;
                if (!hg_beyond(cx, cy, w[0], w[1], w[2], w[3], far)
                    && !(hg_wall_polygon_distance(w, hx, hy, n) > need)) {
                    return 0;
                }
            }
        } else {
            const hg_real inv = HG_R(1.0) / env->grid_cell;
            const hg_real fx0 = hg_fmax(hg_floor((cx - far - env->grid_x0) * inv), HG_R(0.0));
            const hg_real fx1 = hg_fmin(hg_floor((cx + far - env->grid_x0) * inv), (hg_real)(env->grid_nx - 1));
            const hg_real fy0 = hg_fmax(hg_floor((cy - far - env->grid_y0) * inv), HG_R(0.0));
            const hg_real fy1 = hg_fmin(hg_floor((cy + far - env->grid_y0) * inv), (hg_real)(env->grid_ny - 1));
            if (fx0 <= fx1 && fy0 <= fy1) {
                int ix, iy, k;
                for (iy = (int)fy0; iy <= (int)fy1; ++iy) {
                    for (ix = (int)fx0; ix <= (int)fx1; ++ix) {
                        int k0, k1;
                        if (!hg_cell_items(env, iy * env->grid_nx + ix, &k0, &k1)) {
                            return 0;  /* not certified */
                        }
                        for (k = k0; k < k1; ++k) {
                            const hg_real *w = hg_cell_wall(env, k);
                            if (w == NULL) {
                                return 0;
                            }
                            if (!hg_beyond(cx, cy, w[0], w[1], w[2], w[3], far)
                                && !(hg_wall_polygon_distance(w, hx, hy, n) > need)) {
                                return 0;
                            }
                        }
                    }
                }
            }
        }
    }
    return 1;
}
#endif /* HG_WITH_BODY */

#if HG_WITH_RK4
/* Classical fourth-order Runge-Kutta on the state and the running cost J' = g, with
 * ceil(t / RK4_MAX_STEP) equal steps. */
static void hg_integrate_rk4(hg_rhs_fn f, const hg_real *x0, hg_real t, const hg_env *p, hg_real *x_out,
                             hg_real *J)
{
    hg_real x[N_STATES + 1], k1[N_STATES + 1], k2[N_STATES + 1], k3[N_STATES + 1], k4[N_STATES + 1];
    hg_real tmp[N_STATES + 1];
    const long steps = (t > HG_R(0.0)) ? (long)hg_ceil(t / RK4_MAX_STEP) : 0;
    const hg_real h = (steps > 0) ? t / (hg_real)steps : HG_R(0.0);
    long n;
    int i;
    for (i = 0; i < N_STATES; ++i) {
        x[i] = x0[i];
    }
    x[N_STATES] = HG_R(0.0);
    for (n = 0; n < steps; ++n) {
        f(x, p, k1);
        for (i = 0; i <= N_STATES; ++i) tmp[i] = x[i] + HG_R(0.5) * h * k1[i];
        f(tmp, p, k2);
        for (i = 0; i <= N_STATES; ++i) tmp[i] = x[i] + HG_R(0.5) * h * k2[i];
        f(tmp, p, k3);
        for (i = 0; i <= N_STATES; ++i) tmp[i] = x[i] + h * k3[i];
        f(tmp, p, k4);
        for (i = 0; i <= N_STATES; ++i) x[i] += h / HG_R(6.0) * (k1[i] + HG_R(2.0) * k2[i] + HG_R(2.0) * k3[i] + k4[i]);
    }
    for (i = 0; i < N_STATES; ++i) {
        x_out[i] = x[i];
    }
    *J = x[N_STATES];
}
#endif /* HG_WITH_RK4 */

/* dst = src, one state. */
static void hg_copy_state(hg_real *dst, const hg_real *src)
{
    int k;
    for (k = 0; k < N_STATES; ++k) {
        dst[k] = src[k];
    }
}

/* An empty trace (no segment, cost infinite, nothing counted). */
static void hg_trace_clear(hg_trace *t)
{
    t->n_segments = 0;
    t->forced_next = -1;
    t->cost = INFINITY;
    t->explored = t->blocked = t->pruned = t->nodes = 0;
}

/* ==========================================================================================
 * The budget of one call. Every state the event location evaluates (flow, margins, rates) is
 * counted; a call stops when it has evaluated max_evals of them or, every HG_CLOCK_EVERY
 * evaluations and at every dwell segment, when its clock reads past the deadline. A NULL
 * workspace is a call without budget. */
#define HG_CLOCK_EVERY 4

static void hg_budget_start(hg_workspace *ws, const hg_search_opts *opts)
{
    ws->evals = 0;
    ws->expired = 0;
    ws->stop_at = (opts->clock != NULL && opts->deadline > 0.0) ? opts->clock() + opts->deadline : (double)INFINITY;
}

/* Ask for n more state evaluations (n = 0: at a dwell segment); 1 when the call's budget is used
 * up, and then until the next call. The first evaluation of a call is always granted, so that a
 * search resumed call after call always gets on. */
static int hg_budget_spent(hg_workspace *ws, const hg_search_opts *opts, int n)
{
    if (ws == NULL || opts == NULL) {
        return 0;
    }
    if (ws->expired) {
        return 1;
    }
    if (ws->evals > 0) {
        if (opts->max_evals > 0 && ws->evals + n > opts->max_evals) {
            ws->expired = 1;
        } else if (opts->clock != NULL && ws->stop_at < (double)INFINITY
                   && (n == 0 || ws->evals / HG_CLOCK_EVERY != (ws->evals + n) / HG_CLOCK_EVERY)
                   && opts->clock() >= ws->stop_at) {
            ws->expired = 1;
        }
        if (ws->expired) {
            return 1;
        }
    }
    ws->evals += n;
    return 0;
}

/* ==========================================================================================
 * Earliest violation along a dwell. An interval [a, b] is free of violations of margin k when
 * m_k(a) + m_k(b) >= L_k (b - a), with L_k = max(rate_k(a), rate_k(b)) bounding |dm_k/dt| on
 * [a, b] (exact when the rate is monotone or convex in t along the flow, as for constant and
 * constant-rate controls). For no_collision an interval is also free when the body, moving from
 * its pose at a to its pose at b, stays inside the convex hull of the two bodies widened by the
 * interpolation error (b - a)^2 / 8 * max|acceleration| and that region clears every wall.
 * Uncertified intervals are bisected, leftmost first, so the first violation is never skipped;
 * it is bracketed to TTV_TOL and its left end returned. The open intervals live in stack
 * (TTV_STACK of them); with a workspace, every evaluation is charged to its call's budget, and
 * PENDING means the budget ran out before the answer (t_hit and which are then meaningless). */
static void hg_evaluate(int mode, const hg_real *x0, hg_real t, const hg_env *env, hg_real *x, hg_real *m,
                        hg_real *l)
{
    flow_any(mode, x0, t, env, x);
    margins_any(mode, x, env, m);
    rates_any(mode, x, env->params, l);
}

static int hg_first_violation(int mode, const hg_real *x0, hg_real t_cap, hg_real t_block, const hg_env *env,
                              hg_interval *stack, hg_workspace *ws, const hg_search_opts *opts,
                              hg_real *t_hit, int *which)
{
    const int nm = N_MARGINS[mode];
    int top = 0, k;
    long evals = 0;
    *t_hit = t_cap;
    *which = -1;
    if (ws != NULL && ws->ttv_top > 0) {  /* resume where the last call's budget ran out */
        top = ws->ttv_top;
        evals = ws->ttv_evals;
        ws->ttv_top = 0;
    } else {
        for (k = 0; k < MAX_MARGINS; ++k) {
            stack[0].ma[k] = stack[0].mb[k] = stack[0].la[k] = stack[0].lb[k] = HG_R(0.0);
        }
        hg_copy_state(stack[0].xa, x0);
        if (nm == 0) {
            return HG_OK;
        }
        stack[0].a = HG_R(0.0);
        stack[0].b = t_cap;
        margins_any(mode, x0, env, stack[0].ma);
        rates_any(mode, x0, env->params, stack[0].la);
        for (k = 0; k < nm; ++k) {
            if (!(stack[0].ma[k] >= HG_R(0.0))) {
                *t_hit = HG_R(0.0);
                *which = k;
                return HG_OK;
            }
        }
        if (!(t_cap > HG_R(0.0))) {
            return HG_OK;
        }
        if (hg_budget_spent(ws, opts, 2)) {  /* nothing done yet: the segment starts again */
            return HG_PENDING;
        }
        hg_evaluate(mode, x0, t_cap, env, stack[0].xb, stack[0].mb, stack[0].lb);
        top = 1;
    }
    while (top > 0) {
        if (hg_budget_spent(ws, opts, 1)) {  /* the open intervals stay in the stack */
            ws->ttv_top = top;
            ws->ttv_evals = evals;
            return HG_PENDING;
        }
        {
            const hg_interval iv = stack[--top];
            const hg_real w = iv.b - iv.a;
            int certified = 1, negative = -1;
#if HG_WITH_BODY
            int swept = -1;  /* the sweep test, computed at most once per interval */
#endif
            for (k = 0; k < nm; ++k) {
                if (!(iv.mb[k] >= HG_R(0.0))) {
                    certified = 0;
                    if (negative < 0) {
                        negative = k;
                    }
                } else if (iv.ma[k] + iv.mb[k] < hg_fmax(iv.la[k], iv.lb[k]) * w) {
#if HG_WITH_BODY
                    /* The Lipschitz test is blind to motion along a wall; the sweep test is not. */
                    if (COLLISION[mode][k]) {
                        if (swept < 0) {
                            const hg_real stray = HG_R(0.125) * w * w * hg_fmax(accel_any(mode, iv.xa, env->params),
                                                                      accel_any(mode, iv.xb, env->params));
                            swept = hg_sweep_is_clear(iv.xa, iv.xb, stray, env);
                        }
                        if (swept) {
                            continue;
                        }
                    }
#endif
                    certified = 0;
                }
            }
            if (certified) {
                continue;
            }
            if (negative >= 0 && iv.b < t_block) {
                *t_hit = iv.a;  /* a violation before t_block: its exact time is not needed */
                *which = negative;
                return HG_OK;
            }
            if (w <= TTV_TOL) {
                if (negative >= 0) {
                    *t_hit = iv.a;
                    *which = negative;
                    return HG_OK;
                }
                continue;  /* a dip shallower than L * TTV_TOL / 2 touches but does not cross */
            }
            if (++evals > TTV_MAX_EVALS || top + 2 > TTV_STACK) {
                int worst = 0;
                for (k = 1; k < nm && k < MAX_MARGINS; ++k) {
                    if (iv.ma[k] < iv.ma[worst]) {
                        worst = k;
                    }
                }
                *t_hit = iv.a;
                *which = worst;
                return HG_UNRESOLVED;
            }
            {
                hg_interval *right = &stack[top], *left = &stack[top + 1];
                const hg_real c = iv.a + HG_R(0.5) * w;
                right->a = c;
                right->b = iv.b;
                left->a = iv.a;
                left->b = c;
                hg_evaluate(mode, x0, c, env, right->xa, right->ma, right->la);
                for (k = 0; k < N_STATES; ++k) {
                    right->xb[k] = iv.xb[k];
                    left->xa[k] = iv.xa[k];
                    left->xb[k] = right->xa[k];
                }
                for (k = 0; k < MAX_MARGINS; ++k) {
                    right->mb[k] = iv.mb[k];
                    right->lb[k] = iv.lb[k];
                    left->ma[k] = iv.ma[k];
                    left->la[k] = iv.la[k];
                    left->mb[k] = right->ma[k];
                    left->lb[k] = right->la[k];
                }
                top += 2;
            }
        }
    }
    return HG_OK;
}

/* ==========================================================================================
 * Restricted H-predictive traces (Definition 4.2), depth first with an explicit stack of frames
 * in the workspace (one per depth, at most MAX_SEGMENTS): each dwell is the longest time the
 * invariant holds, clipped to [t_min, t_max] and to the horizon; a branch whose invariant fails
 * before t_min is cut as blocked; a dwell ended by an invariant with a forced transition
 * continues in the forced mode only. With opts->bound, successors are tried cheapest first (the
 * hint's mode before them while the path follows the hint) and a branch whose running cost (or
 * its lower bound after the shortest possible dwell) already reaches the best complete trace is
 * cut; with opts->bound = 2, that lower bound also counts the cost still to come up to the horizon
 * (hg_rest_bound). The cost is a sum of nonnegative segment costs, plus with HG_WITH_TERMINAL the
 * nonnegative terminal cost phi(x(H)) of a trace that reaches the horizon, and both bounds are
 * below it, so the chosen trace is the same as without them, up to ties. A complete trace is known early (the cheapest successor is
 * followed to the horizon first), so a search stopped by its budget is anytime: it gives the best
 * complete trace found so far, and can be resumed. */
/* A lower bound of the cost over [t0, t1] s from state x: with g >= c |p - (a, b)|^2 and the pose
 * point p moving at most v m/s, the distance d from (a, b) is at least d(x) - v s after s seconds,
 * so the cost is at least F(t1) - F(t0), F(T) = ∫_0^T c max(0, d - v s)^2 ds = c (d^3 - max(0, d - v T)^3)
 * / (3 v) (c d^2 T for v = 0), shrunk by BOUND_SHRINK so that rounding never makes it exceed the cost. 0
 * without a bound (the model's cost is not of that form, or a weight is negative). */
static hg_real hg_rest_bound(const hg_workspace *ws, const hg_real *x, hg_real t0, hg_real t1)
{
#if HG_WITH_COST_BOUND
    const hg_real c = ws->cost_bound[0], v = ws->cost_bound[3];
    hg_real d, f0, f1;
    if (!(c > HG_R(0.0)) || !(t1 > t0)) {
        return HG_R(0.0);
    }
    d = hg_hypot(x[POSE_X] - ws->cost_bound[1], x[POSE_Y] - ws->cost_bound[2]);
    if (v > HG_R(0.0)) {
        const hg_real r0 = hg_fmax(HG_R(0.0), d - v * t0), r1 = hg_fmax(HG_R(0.0), d - v * t1);
        f0 = r0 * r0 * r0;
        f1 = r1 * r1 * r1;
        return (HG_R(1.0) - BOUND_SHRINK) * c * (f0 - f1) / (HG_R(3.0) * v);
    }
    return (HG_R(1.0) - BOUND_SHRINK) * c * d * d * (t1 - t0);
#else
    (void)ws;
    (void)x;
    (void)t0;
    (void)t1;
    return HG_R(0.0);
#endif
}

/* The bound's terms for env's parameters (all 0 when there is no bound or it does not hold). */
static void hg_rest_bound_setup(hg_workspace *ws, const hg_env *env)
{
    int k;
    for (k = 0; k < 4; ++k) {
        ws->cost_bound[k] = HG_R(0.0);
    }
#if HG_WITH_COST_BOUND
    {
        hg_real t[5];
        cost_bound_terms(env->params, t);
        if (t[0] > HG_R(0.0) && t[4] >= HG_R(0.0) && t[3] >= HG_R(0.0) && isfinite(t[0]) && isfinite(t[1]) && isfinite(t[2])
            && isfinite(t[3])) {
            for (k = 0; k < 4; ++k) {
                ws->cost_bound[k] = t[k];
            }
        }
    }
#else
    (void)env;
#endif
}

static void hg_frame_enter(hg_workspace *ws, int prev, int forced, const hg_real *x, hg_real elapsed, hg_real cost)
{
    hg_frame *f = &ws->frames[ws->depth++];
    f->prev = prev;
    f->forced = forced;
    f->n = -1;
    f->next = 0;
    f->elapsed = elapsed;
    f->cost = cost;
    hg_copy_state(f->x, x);
}

/* 1 when the path to depth d (ws->modes[0..d-1]) is the hint's. */
static int hg_on_hint(const hg_workspace *ws, int d)
{
    int k;
    if (d >= ws->n_hint) {
        return 0;
    }
    for (k = 0; k < d; ++k) {
        if (ws->modes[k] != ws->hint[k]) {
            return 0;
        }
    }
    return 1;
}

/* The successors of frame f at depth d, with their lower bounds, in the order they are tried. */
static void hg_frame_list(hg_workspace *ws, hg_frame *f, int d, const hg_env *env, const hg_search_opts *o)
{
    const hg_real cap = hg_fmin(o->t_max, o->horizon - f->elapsed);
    const hg_real shortest = hg_fmin(o->t_min, cap);
    hg_trace *best = &ws->best;
    int list[N_MODES + 1];
    int n = 0, nc = 0, i, k;
    if (f->forced >= 0) {
        list[n++] = f->forced;
    } else {
        for (i = 0; SUCCESSORS[f->prev][i] >= 0; ++i) {
            list[n++] = SUCCESSORS[f->prev][i];
        }
    }
    for (i = 0; i < n; ++i) {
        hg_candidate *c = &f->cand[nc];
        c->q = list[i];
        if (c->q != f->prev) {
            if (!transition_any(f->prev, c->q, f->x, env->params, c->xr)) {
                continue;
            }
        } else {
            hg_copy_state(c->xr, f->x);
        }
        c->lower = f->cost;
        if (o->bound) {
            /* g >= 0, so no dwell of q can cost less than its shortest one, and the rest of the
             * horizon no less than the bound of the cost to come */
            c->lower += segment_cost_any(c->q, c->xr, shortest, env);
            if (o->bound > 1) {
                c->lower += hg_rest_bound(ws, c->xr, shortest, o->horizon - f->elapsed);
            }
            if (best->n_segments > 0 && c->lower >= best->cost) {
                best->pruned += 1;
                continue;
            }
        }
        ++nc;
    }
    if (o->bound) {  /* cheapest first: a good trace early makes the bound bite */
        for (i = 1; i < nc; ++i) {
            const hg_candidate tmp = f->cand[i];
            for (k = i - 1; k >= 0 && f->cand[k].lower > tmp.lower; --k) {
                f->cand[k + 1] = f->cand[k];
            }
            f->cand[k + 1] = tmp;
        }
    }
    if (hg_on_hint(ws, d)) {  /* the hint's mode first: its trace becomes the first bound */
        for (i = 0; i < nc && f->cand[i].q != ws->hint[d]; ++i) {
        }
        if (i < nc) {
            const hg_candidate tmp = f->cand[i];
            for (k = i; k > 0; --k) {
                f->cand[k] = f->cand[k - 1];
            }
            f->cand[0] = tmp;
        }
    }
    f->n = nc;
}

/* Go on with the search until it is over (OK), its node budget is spent (TRUNCATED) or the call's
 * budget is (PENDING: call again to resume). */
static int hg_search_run(hg_workspace *ws, const hg_env *env, const hg_search_opts *o)
{
    hg_trace *best = &ws->best;
    while (ws->depth > 0) {
        const int d = ws->depth - 1;
        hg_frame *f = &ws->frames[d];
        const hg_real cap = hg_fmin(o->t_max, o->horizon - f->elapsed);
        const hg_real shortest = hg_fmin(o->t_min, cap);
        const hg_candidate *c;
        hg_real t_hit, dwell, total;
        int which, status, next_forced = -1, q;
        if (f->n < 0) {
            hg_frame_list(ws, f, d, env, o);
        }
        if (f->next >= f->n) {
            ws->depth -= 1;
            continue;
        }
        c = &f->cand[f->next];
        q = c->q;
        if (o->bound && best->n_segments > 0 && c->lower >= best->cost) {
            best->pruned += 1;
            f->next += 1;
            continue;
        }
        if (best->nodes >= o->max_nodes) {
            return HG_TRUNCATED;
        }
        if (ws->ttv_top == 0 && hg_budget_spent(ws, o, 0)) {
            return HG_PENDING;
        }
        status = hg_first_violation(q, c->xr, cap, shortest - DWELL_EPS, env, ws->intervals, ws, o, &t_hit, &which);
        if (status == HG_PENDING) {
            return HG_PENDING;  /* this segment is evaluated again when the search resumes */
        }
        best->nodes += 1;
        f->next += 1;
        if (which >= 0 && t_hit < shortest - DWELL_EPS) {
            best->blocked += 1;
            continue;
        }
        dwell = (which >= 0) ? t_hit : cap;
        if (which >= 0 && status == HG_OK) {
            next_forced = FORCED[q][which];
        }
        total = f->cost + segment_cost_any(q, c->xr, dwell, env);
        if (o->bound && best->n_segments > 0 && total >= best->cost) {
            best->pruned += 1;
            continue;
        }
        ws->modes[d] = q;
        ws->dwells[d] = dwell;
        if (d == 0) {
            ws->forced_first = next_forced;
        }
        if (f->elapsed + dwell >= o->horizon - DWELL_EPS) {
#if HG_WITH_TERMINAL
            {
                hg_real xe[N_STATES];
                flow_any(q, c->xr, dwell, env, xe);
                total += terminal_cost(xe, env);
            }
#endif
            best->explored += 1;
            if (best->n_segments == 0 || total < best->cost) {
                int k;
                best->n_segments = d + 1;
                best->cost = total;
                best->forced_next = ws->forced_first;
                for (k = 0; k <= d; ++k) {
                    best->modes[k] = ws->modes[k];
                    best->dwells[k] = ws->dwells[k];
                }
            }
        } else if (d + 1 < MAX_SEGMENTS) {
            hg_real xn[N_STATES];
            flow_any(q, c->xr, dwell, env, xn);
            if (o->bound > 1 && best->n_segments > 0
                && total + hg_rest_bound(ws, xn, HG_R(0.0), o->horizon - f->elapsed - dwell) >= best->cost) {
                best->pruned += 1;  /* what is still to come costs too much */
                continue;
            }
            hg_frame_enter(ws, q, next_forced, xn, f->elapsed + dwell, total);
        }
    }
    return HG_OK;
}

/* ==========================================================================================
 * Public API: argument checks, then the kernels above. */
static int hg_check_env(const hg_env *env)
{
    if (env == NULL || (N_PARAMS > 0 && env->params == NULL)) {
        return HG_ERR_NULL;
    }
    if (env->n_walls < 0 || (env->n_walls > 0 && env->walls == NULL)) {
        return HG_ERR_ARG;
    }
    if (!(env->safety >= HG_R(0.0)) || !(env->clearance_cap > HG_R(0.0)) || !isfinite(env->safety)
        || !isfinite(env->clearance_cap)) {
        return HG_ERR_ARG;
    }
    if (env->field != NULL && (env->field_nx < 2 || env->field_ny < 2 || !(env->field_h > HG_R(0.0))
                               || !isfinite(env->field_h) || env->field_nx > HG_INT_LIMIT / env->field_ny
                               || !isfinite(env->field_x0) || !isfinite(env->field_y0))) {
        return HG_ERR_ARG;
    }
    /* the grid: its grid_nx * grid_ny + 1 offsets must be indexable by an int, and the cells
     * finite (an infinite origin or cell size would hide every wall) */
    if (env->cell_start != NULL && (env->cell_walls == NULL || env->grid_nx <= 0 || env->grid_ny <= 0
                                    || env->grid_nx > (HG_INT_LIMIT - 1) / env->grid_ny
                                    || !(env->grid_cell > HG_R(0.0)) || !isfinite(env->grid_cell)
                                    || !isfinite(env->grid_x0) || !isfinite(env->grid_y0))) {
        return HG_ERR_ARG;
    }
    return HG_OK;
}

static int hg_check_state(const hg_real *x)
{
    int i;
    if (x == NULL) {
        return HG_ERR_NULL;
    }
    for (i = 0; i < N_STATES; ++i) {
        if (!isfinite(x[i])) {
            return HG_ERR_NONFINITE;
        }
    }
    return HG_OK;
}

static int hg_check_time(hg_real t)
{
    if (!isfinite(t)) {
        return HG_ERR_NONFINITE;
    }
    if (t < HG_R(0.0) || t > T_LIMIT || t / RK4_MAX_STEP > RK4_MAX_STEPS) {
        return HG_ERR_ARG;
    }
    return HG_OK;
}

/* The environment and a state x of a call. */
static int hg_check_point(const hg_real *x, const hg_env *env)
{
    const int status = hg_check_env(env);
    return (status == HG_OK) ? hg_check_state(x) : status;
}

static int hg_check_call(int mode, const hg_real *x, hg_real t, const hg_env *env)
{
    int status;
    if (mode < 0 || mode >= N_MODES) {
        return HG_ERR_MODE;
    }
    status = hg_check_point(x, env);
    if (status == HG_OK) {
        status = hg_check_time(t);
    }
    return status;
}

/* Number of margins of a mode (the length of its invariant), or ERR_MODE. */
static int hg_n_margins(int mode)
{
    return (mode < 0 || mode >= N_MODES) ? HG_ERR_MODE : N_MARGINS[mode];
}

/* x = flow of mode from x0 after t seconds. */
static int hg_flow(int mode, const hg_real *x0, hg_real t, const hg_env *env, hg_real *x)
{
    const int status = hg_check_call(mode, x0, t, env);
    if (status != HG_OK) {
        return status;
    }
    if (x == NULL) {
        return HG_ERR_NULL;
    }
    flow_any(mode, x0, t, env, x);
    return HG_OK;
}

/* m[0 .. n_margins(mode)) = margins of the invariants of mode at x (>= 0 holds). */
static int hg_margins(int mode, const hg_real *x, const hg_env *env, hg_real *m)
{
    const int status = hg_check_call(mode, x, HG_R(0.0), env);
    if (status != HG_OK) {
        return status;
    }
    if (m == NULL) {
        return HG_ERR_NULL;
    }
    margins_any(mode, x, env, m);
    return HG_OK;
}

/* Earliest t in [0, t_cap] at which an invariant of mode fails along its flow from x0: t_hit is
 * the last time it provably holds (within TTV_TOL of the crossing) and which the failing margin;
 * which = -1 and t_hit = t_cap when it holds throughout. Returns UNRESOLVED when the evaluation
 * budget ran out; t_hit is then a conservative early stop. */
static int hg_time_to_violation(int mode, const hg_real *x0, hg_real t_cap, const hg_env *env,
                                hg_real *t_hit, int *which)
{
    const int status = hg_check_call(mode, x0, t_cap, env);
    if (status != HG_OK) {
        return status;
    }
    if (t_hit == NULL || which == NULL) {
        return HG_ERR_NULL;
    }
    {
        hg_interval stack[TTV_STACK];
        return hg_first_violation(mode, x0, t_cap, HG_R(0.0), env, stack, NULL, NULL, t_hit, which);
    }
}

/* J = ∫_0^t g(x(s), cf(x(s))) ds along the flow of mode from x0. */
static int hg_segment_cost(int mode, const hg_real *x0, hg_real t, const hg_env *env, hg_real *J)
{
    const int status = hg_check_call(mode, x0, t, env);
    if (status != HG_OK) {
        return status;
    }
    if (J == NULL) {
        return HG_ERR_NULL;
    }
    *J = segment_cost_any(mode, x0, t, env);
    return HG_OK;
}

/* phi = the terminal cost at state x (0 for a model without one). */
static int hg_terminal(const hg_real *x, const hg_env *env, hg_real *phi)
{
    const int status = hg_check_point(x, env);
    if (status != HG_OK) {
        return status;
    }
    if (phi == NULL) {
        return HG_ERR_NULL;
    }
#if HG_WITH_TERMINAL
    *phi = terminal_cost(x, env);
#else
    *phi = HG_R(0.0);
#endif
    return HG_OK;
}

/* x_out = A(from, to)(x); returns 1 when the transition is in delta and its extra guard holds,
 * 0 when it is not enabled, or a negative error. The target invariant is not checked here. */
static int hg_transition(int from, int to, const hg_real *x, const hg_env *env, hg_real *x_out)
{
    int i, status = hg_check_call(from, x, HG_R(0.0), env);
    if (status != HG_OK) {
        return status;
    }
    if (to < 0 || to >= N_MODES) {
        return HG_ERR_MODE;
    }
    if (x_out == NULL) {
        return HG_ERR_NULL;
    }
    for (i = 0; SUCCESSORS[from][i] >= 0; ++i) {
        if (SUCCESSORS[from][i] == to) {
            return (to == from) ? (transition_any(from, from, x, env->params, x_out), 1)
                                : transition_any(from, to, x, env->params, x_out);
        }
    }
    return 0;
}

static int hg_check_opts(const hg_search_opts *opts)
{
    if (opts == NULL) {
        return HG_ERR_NULL;
    }
    if (!(opts->t_min > HG_R(0.0)) || !(opts->t_max >= opts->t_min) || !(opts->horizon > HG_R(0.0))
        || !isfinite(opts->horizon) || !isfinite(opts->t_max)
        || opts->horizon / opts->t_min > (hg_real)MAX_HORIZON_DWELLS || opts->max_nodes <= 0
        || opts->max_evals < 0 || !(opts->deadline >= 0.0) || !isfinite(opts->deadline)
        || hg_check_time(opts->t_max) != HG_OK) {  /* every dwell is at most t_max */
        return HG_ERR_ARG;
    }
    return HG_OK;
}

/* Start a search for the least-cost restricted H-predictive trace from mode at x0 (forced >= 0:
 * the first mode must be that one) in ws; hint (n_hint modes, or NULL) is a trace tried first,
 * e.g. the rest of the previous decision's. Nothing is evaluated until hg_search_resume. */
static int hg_search_begin(hg_workspace *ws, int mode, int forced, const hg_real *x0, const hg_env *env,
                           const hg_search_opts *opts, const int *hint, int n_hint)
{
    int status = hg_check_call(mode, x0, HG_R(0.0), env), k;
    if (status == HG_OK) {
        status = hg_check_opts(opts);
    }
    if (status != HG_OK) {
        return status;
    }
    if (ws == NULL || (hint == NULL && n_hint > 0)) {
        return HG_ERR_NULL;
    }
    if (forced < -1 || forced >= N_MODES || n_hint < 0) {
        return HG_ERR_ARG;
    }
    ws->n_hint = 0;
    for (k = 0; k < n_hint && k < MAX_SEGMENTS; ++k) {
        if (hint[k] < 0 || hint[k] >= N_MODES) {
            return HG_ERR_MODE;
        }
        ws->hint[ws->n_hint++] = hint[k];
    }
    hg_trace_clear(&ws->best);
    ws->forced_first = -1;
    ws->depth = 0;
    ws->ttv_top = 0;
    ws->ttv_evals = 0;
    hg_rest_bound_setup(ws, env);
    hg_frame_enter(ws, mode, forced, x0, HG_R(0.0), HG_R(0.0));
    return HG_OK;
}

/* Go on with the search of ws within opts' budget for this call; best = the best complete trace
 * so far (n_segments = 0: none, or every trace is blocked when the search is over). Returns OK when
 * the search is over, PENDING when the call's budget ran out first (call again to go on: env and
 * opts must be those it began with), TRUNCATED when the node budget did (the search is over). */
static int hg_search_resume(hg_workspace *ws, const hg_env *env, const hg_search_opts *opts, hg_trace *best)
{
    int status = hg_check_env(env);
    if (status == HG_OK) {
        status = hg_check_opts(opts);
    }
    if (status != HG_OK) {
        return status;
    }
    if (ws == NULL || best == NULL) {
        return HG_ERR_NULL;
    }
    if (ws->depth < 0 || ws->depth > MAX_SEGMENTS) {
        return HG_ERR_ARG;
    }
    hg_budget_start(ws, opts);
    status = hg_search_run(ws, env, opts);
    if (status == HG_TRUNCATED) {
        ws->depth = 0;
    }
    *best = ws->best;
    return status;
}

/* The least-cost restricted H-predictive trace from mode at x0, in one call: begin, then resume
 * once. Returns TRUNCATED when a budget ran out (best is then the best trace found so far). */
static int hg_search(int mode, int forced, const hg_real *x0, const hg_env *env, const hg_search_opts *opts,
                     hg_workspace *ws, hg_trace *best)
{
    int status = hg_search_begin(ws, mode, forced, x0, env, opts, NULL, 0);
    if (status == HG_OK) {
        if (best == NULL) {
            return HG_ERR_NULL;
        }
        status = hg_search_resume(ws, env, opts, best);
    }
    return (status == HG_PENDING) ? HG_TRUNCATED : status;
}

/* Batched forms: n calls with rows of x0 (n x N_STATES) and per-row times; stop at the first error. */
static int hg_flow_batch(int mode, int n, const hg_real *x0, const hg_real *t, const hg_env *env, hg_real *x)
{
    int i, status = HG_OK;
    if (n < 0 || (n > 0 && (x0 == NULL || t == NULL || x == NULL))) {
        return (n < 0) ? HG_ERR_ARG : HG_ERR_NULL;
    }
    for (i = 0; i < n && status == HG_OK; ++i) {
        status = hg_flow(mode, x0 + (size_t)i * N_STATES, t[i], env, x + (size_t)i * N_STATES);
    }
    return status;
}

static int hg_margins_batch(int mode, int n, const hg_real *x, const hg_env *env, hg_real *m)
{
    int i, status = HG_OK;
    if (n < 0 || (n > 0 && (x == NULL || m == NULL))) {
        return (n < 0) ? HG_ERR_ARG : HG_ERR_NULL;
    }
    for (i = 0; i < n && status == HG_OK; ++i) {
        status = hg_margins(mode, x + (size_t)i * N_STATES, env, m + (size_t)i * MAX_MARGINS);
    }
    return status;
}

static int hg_time_to_violation_batch(int mode, int n, const hg_real *x0, const hg_real *t_cap,
                                      const hg_env *env, hg_real *t_hit, int *which)
{
    int i, status = HG_OK;
    if (n < 0 || (n > 0 && (x0 == NULL || t_cap == NULL || t_hit == NULL || which == NULL))) {
        return (n < 0) ? HG_ERR_ARG : HG_ERR_NULL;
    }
    for (i = 0; i < n && status >= HG_OK; ++i) {
        status = hg_time_to_violation(mode, x0 + (size_t)i * N_STATES, t_cap[i], env, t_hit + i, which + i);
    }
    return status;
}

static int hg_segment_cost_batch(int mode, int n, const hg_real *x0, const hg_real *t,
                                 const hg_env *env, hg_real *J)
{
    int i, status = HG_OK;
    if (n < 0 || (n > 0 && (x0 == NULL || t == NULL || J == NULL))) {
        return (n < 0) ? HG_ERR_ARG : HG_ERR_NULL;
    }
    for (i = 0; i < n && status == HG_OK; ++i) {
        status = hg_segment_cost(mode, x0 + (size_t)i * N_STATES, t[i], env, J + i);
    }
    return status;
}

/* ==========================================================================================
 * The controller step: the supervisor of Definition 4.3 as it runs on a board. At each step the
 * plant is in mode at x at time now; the step predicts the state t_run ahead (the switch happens
 * after the computation), carries the forced transition of the last dwell if it ran to its end,
 * searches within the step's budget with the rest of the last trace tried first, and commands
 * the first segment of the best complete trace (DECIDED). When the budget ran out before any
 * complete trace, it follows the rest of the last trace, its next segment certified again from
 * the predicted state (FALLBACK: that trace was certified collision-free, so recursive
 * feasibility holds while it lasts); when nothing of it is left, the safe mode for t_min (SAFE);
 * when every trace is blocked, BLOCKED. A command's dwell counts from now: the plant runs t_run
 * more in mode, then to_mode for the rest. */
static int hg_controller_init(hg_controller *ctrl, const hg_env *env, const hg_controller_opts *opts,
                              hg_workspace *ws)
{
    int status;
    if (ctrl == NULL || env == NULL || opts == NULL || ws == NULL) {
        return HG_ERR_NULL;
    }
    status = hg_check_env(env);
    if (status == HG_OK) {
        status = hg_check_opts(&opts->search);
    }
    if (status != HG_OK) {
        return status;
    }
    if (!(opts->t_run >= HG_R(0.0)) || !(opts->t_run <= opts->search.t_min) || opts->safe_mode < -1
        || opts->safe_mode >= N_MODES) {
        return HG_ERR_ARG;
    }
    ctrl->env = env;
    ctrl->opts = opts;
    ctrl->ws = ws;
    ctrl->last_to = -1;
    ctrl->last_now = 0.0;
    ctrl->last_dwell = HG_R(0.0);
    ctrl->last_forced_next = -1;
    ctrl->plan_start = 0.0;
    hg_trace_clear(&ctrl->plan);
    ctrl->steps = ctrl->truncated = ctrl->fallbacks = ctrl->safe_stops = 0;
    return HG_OK;
}

/* The mode forced on a step at now in mode: the last command's forced successor when its dwell
 * ran to its end in the mode it commanded, else -1. */
static int hg_controller_forced(const hg_controller *ctrl, double now, int mode)
{
    if (ctrl->last_to < 0 || mode != ctrl->last_to || ctrl->last_forced_next < 0) {
        return -1;
    }
    return (now >= ctrl->last_now + (double)ctrl->last_dwell - (double)TIME_TIE) ? ctrl->last_forced_next : -1;
}

/* The rest of the plan from its time s (s after its start), as a trace in rest (first segment cut). */
static void hg_plan_rest(const hg_trace *plan, hg_real s, hg_trace *rest)
{
    hg_real begin = HG_R(0.0);
    int k;
    hg_trace_clear(rest);
    for (k = 0; k < plan->n_segments; ++k) {
        const hg_real end = begin + plan->dwells[k];
        if (end > s + DWELL_EPS) {
            rest->modes[rest->n_segments] = plan->modes[k];
            rest->dwells[rest->n_segments] = end - hg_fmax(begin, s);
            rest->n_segments += 1;
        }
        begin = end;
    }
    rest->forced_next = (rest->n_segments > 0) ? plan->forced_next : -1;
}

/* cmd commands to_mode until dwell s after the step, with this status and forced successor. */
static void hg_command_set(hg_command *cmd, int status, int to_mode, hg_real dwell, int forced_next)
{
    cmd->status = status;
    cmd->to_mode = to_mode;
    cmd->dwell = dwell;
    cmd->forced_next = forced_next;
}

/* The fallback: the next segment of rest (the last trace from the switch on), entered from mode at
 * the predicted state xs and certified again (the walls may be new), cut where its invariant now
 * fails. 1 when cmd follows it, 0 when nothing of it can be followed. */
static int hg_controller_fall_back(hg_controller *ctrl, int mode, int forced, const hg_real *xs, const hg_trace *rest,
                                   hg_command *cmd)
{
    hg_real xr[N_STATES], t_hit;
    int which, q;
    if (rest->n_segments == 0 || (forced >= 0 && rest->modes[0] != forced)) {
        return 0;
    }
    q = rest->modes[0];
    if (q == mode) {
        hg_copy_state(xr, xs);
    } else if (!transition_any(mode, q, xs, ctrl->env->params, xr)) {
        return 0;
    }
    if (hg_first_violation(q, xr, rest->dwells[0], HG_R(0.0), ctrl->env, ctrl->ws->intervals, NULL, NULL, &t_hit,
                           &which) < 0 || !(t_hit > DWELL_EPS)) {
        return 0;
    }
    hg_command_set(cmd, HG_CMD_FALLBACK, q, ctrl->opts->t_run + t_hit,
                   (which >= 0) ? FORCED[q][which] : (rest->n_segments == 1 ? rest->forced_next : -1));
    cmd->trace = *rest;
    cmd->trace.dwells[0] = t_hit;
    cmd->trace.cost = NAN;
    if (which >= 0) {
        cmd->trace.n_segments = 1;  /* the rest after a cut is no longer certified */
    }
    return 1;
}

/* Decide without committing: cmd for the plant in mode at x at time now (s). */
static int hg_controller_decide(hg_controller *ctrl, double now, int mode, const hg_real *x, hg_command *cmd)
{
    const hg_controller_opts *o;
    hg_real xs[N_STATES];
    hg_trace rest;
    int status, forced;
    if (ctrl == NULL || cmd == NULL) {
        return HG_ERR_NULL;
    }
    o = ctrl->opts;
    status = hg_check_call(mode, x, o->t_run, ctrl->env);
    if (status == HG_OK && !isfinite(now)) {
        status = HG_ERR_NONFINITE;
    }
    if (status != HG_OK) {
        return status;
    }
    forced = hg_controller_forced(ctrl, now, mode);
    cmd->from_mode = mode;
    cmd->forced = forced >= 0;
    if (o->t_run > HG_R(0.0)) {
        flow_any(mode, x, o->t_run, ctrl->env, xs);
    } else {
        hg_copy_state(xs, x);
    }
    hg_plan_rest(&ctrl->plan, (hg_real)(now + (double)o->t_run - ctrl->plan_start), &rest);
    status = hg_search_begin(ctrl->ws, mode, forced, xs, ctrl->env, &o->search, rest.modes, rest.n_segments);
    if (status == HG_OK) {
        status = hg_search_resume(ctrl->ws, ctrl->env, &o->search, &cmd->trace);
    }
    if (status < 0) {
        return status;
    }
    cmd->truncated = status != HG_OK;
    if (cmd->trace.n_segments > 0) {
        hg_command_set(cmd, HG_CMD_DECIDED, cmd->trace.modes[0], cmd->trace.dwells[0], cmd->trace.forced_next);
    } else if (!cmd->truncated) {
        hg_command_set(cmd, HG_CMD_BLOCKED, -1, HG_R(0.0), -1);
    } else if (!hg_controller_fall_back(ctrl, mode, forced, xs, &rest, cmd)) {
        hg_trace_clear(&cmd->trace);
        if (o->safe_mode >= 0) {
            hg_command_set(cmd, HG_CMD_SAFE, o->safe_mode, o->t_run + o->search.t_min, -1);
        } else {
            hg_command_set(cmd, HG_CMD_BLOCKED, -1, HG_R(0.0), -1);
        }
    }
    return HG_OK;
}

/* Commit cmd, decided (or chosen by the caller) at now: the next step carries its forced
 * successor, and its trace is the plan a later step falls back on. */
static int hg_controller_commit(hg_controller *ctrl, double now, const hg_command *cmd)
{
    if (ctrl == NULL || cmd == NULL) {
        return HG_ERR_NULL;
    }
    if (!isfinite(now) || cmd->to_mode < -1 || cmd->to_mode >= N_MODES || cmd->trace.n_segments < 0
        || cmd->trace.n_segments > MAX_SEGMENTS || !(cmd->dwell >= HG_R(0.0))) {
        return HG_ERR_ARG;
    }
    ctrl->steps += 1;
    ctrl->truncated += cmd->truncated != 0;
    ctrl->fallbacks += cmd->status == HG_CMD_FALLBACK;
    ctrl->safe_stops += cmd->status == HG_CMD_SAFE;
    ctrl->last_to = cmd->to_mode;
    ctrl->last_now = now;
    ctrl->last_dwell = cmd->dwell;
    ctrl->last_forced_next = cmd->forced_next;
    ctrl->plan = cmd->trace;
    ctrl->plan_start = now + (double)ctrl->opts->t_run;
    return HG_OK;
}

/* decide, then commit: one control move. */
static int hg_controller_step(hg_controller *ctrl, double now, int mode, const hg_real *x, hg_command *cmd)
{
    const int status = hg_controller_decide(ctrl, now, mode, x, cmd);
    return (status == HG_OK) ? hg_controller_commit(ctrl, now, cmd) : status;
}
