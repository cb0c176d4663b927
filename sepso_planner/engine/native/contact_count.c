/* The exact contact count of geometry.contact_count_lanes, on CPU, skipping what provably cannot touch.

   Same inputs and the same float arithmetic as the tensor expression (compiled with
   -ffp-contract=off, so no product is fused into an addition), so the counts are equal:
   paths in lane layout px, py (P, B), B paths of P points; E obstacle rows c -> d with a
   per-row reach; the robot radius; the count (B,) written to out.

   Paths go eight at a time (one SIMD register of floats).  A row is tested in full only
   where its own box, grown by the radius, its reach, the tolerance and a margin, meets the
   box of at least one of the eight segments: a pair
   further apart can neither cross nor come within reach (each near test compares a squared
   distance that the margin keeps far from its bound).  The winding term of the segment's
   start point is exactly 0 wherever that point's y lies outside the row's y range, as its
   two comparisons on y are then false, so it is skipped there too.  Padding rows
   (valid == 0) add nothing in the expression and are left out. */

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define LANES 8
typedef float vf __attribute__((vector_size(LANES * sizeof(float))));
typedef int32_t vi __attribute__((vector_size(LANES * sizeof(float))));

typedef struct {
    float cx, cy, dx, dy, ex, ey, ee, reach2;
    float x0, x1, y0, y1; /* the row's box grown by its whole reach and the margin */
    float ylo, yhi;       /* the row's own y range (winding) */
} Row;

/* A run of rows: a polygon's edges when `closed` (its last edge ends where its first starts), or a disc's row. */
typedef struct {
    int first, count, closed;
    float x0, x1, y0, y1; /* the union of its rows' grown boxes */
} Loop;

static inline vf splat(float v) { return (vf){v, v, v, v, v, v, v, v}; }
static inline vf as_unit(vi mask) { return (vf)(mask & (vi)splat(1.0f)); }

/* Whether any lane of a comparison's mask is set. */
static inline int any(vi mask) {
    uint64_t w[sizeof(vi) / 8];
    memcpy(w, &mask, sizeof w);
    uint64_t acc = 0;
    for (size_t i = 0; i < sizeof(vi) / 8; i++) acc |= w[i];
    return acc != 0;
}
static inline vf pick(vi mask, vf a, vf b) { return (vf)((mask & (vi)a) | (~mask & (vi)b)); }
static inline vf vmin(vf a, vf b) { return pick(a < b, a, b); }
static inline vf vmax(vf a, vf b) { return pick(a > b, a, b); }

/* Point o against row r: within reach (1 or 0) plus its winding term (+1, -1 or 0); t is returned for the crossing test. */
static inline vf near_point(const Row *r, vf ox, vf oy, vf *t_out, int full) {
    vf ocx = ox - splat(r->cx), ocy = oy - splat(r->cy);
    vf ex = splat(r->ex), ey = splat(r->ey);
    vf t = ex * ocy - ey * ocx;
    *t_out = t;
    vf cy = splat(r->cy), dy = splat(r->dy);
    vi up = (cy <= oy) & (dy > oy) & (t > splat(0.0f));
    vi down = (dy <= oy) & (cy > oy) & (t < splat(0.0f));
    vf term = as_unit(up) - as_unit(down);
    if (!full) return term;
    vf ee = splat(r->ee), reach2 = splat(r->reach2);
    vf dot = ex * ocx + ey * ocy;
    vi on_line = (t * t <= reach2 * ee) & (dot >= splat(0.0f)) & (dot <= ee);
    if (!(r->ee > 0.0f)) on_line = (vi)splat(0.0f);
    vi near = on_line | (ocx * ocx + ocy * ocy <= reach2);
    return as_unit(near) + term;
}

/* Segments a -> a + u of eight paths against row r: proper crossing or the row's start vertex within reach of the interior. */
static inline vf near_segment(const Row *r, vf ax, vf ay, vf ux, vf uy, vf uu, vf t_a) {
    vf acx = splat(r->cx) - ax, acy = splat(r->cy) - ay;
    vf ex = splat(r->ex), ey = splat(r->ey);
    vf s_c = ux * acy - uy * acx;
    vf k = ux * ey - uy * ex;
    vf zero = splat(0.0f);
    vi proper = (s_c * (s_c + k) < zero) & (t_a * (t_a - k) < zero);
    vf dot_c = ux * acx + uy * acy;
    vi near_c = (s_c * s_c <= splat(r->reach2) * uu) & (dot_c >= zero) & (dot_c <= uu) & (uu > zero);
    return as_unit(proper | near_c);
}

/* Lanes whose box [x0, x1] x [y0, y1] meets the grown box of a row or loop `r`. */
#define boxes_meet(r, x0, x1, y0, y1) \
    (((x0) <= splat((r)->x1)) & (splat((r)->x0) <= (x1)) & ((y0) <= splat((r)->y1)) & (splat((r)->y0) <= (y1)))

/* Lanes whose point y lies in row r's y range (elsewhere its winding term is exactly 0). */
static inline vi in_y_range(const Row *r, vf oy) { return (oy >= splat(r->ylo)) & (oy <= splat(r->yhi)); }

static int make_rows(const float *c, const float *d, const float *reach, const uint8_t *valid, int64_t E, float radius,
                     float tolerance, float margin, Row *rows) {
    int n = 0;
    for (int64_t e = 0; e < E; e++) {
        if (!valid[e]) continue;
        Row *r = &rows[n++];
        r->cx = c[2 * e]; r->cy = c[2 * e + 1]; r->dx = d[2 * e]; r->dy = d[2 * e + 1];
        r->ex = r->dx - r->cx; r->ey = r->dy - r->cy;
        r->ee = r->ex * r->ex + r->ey * r->ey;
        float reach_r = radius + (reach[e] + tolerance);
        r->reach2 = reach_r * reach_r;
        float scale = fmaxf(fmaxf(fabsf(r->cx), fabsf(r->cy)), fmaxf(fabsf(r->dx), fabsf(r->dy)));
        float grow = reach_r + margin * (1.0f + scale);
        r->x0 = fminf(r->cx, r->dx) - grow; r->x1 = fmaxf(r->cx, r->dx) + grow;
        r->y0 = fminf(r->cy, r->dy) - grow; r->y1 = fmaxf(r->cy, r->dy) + grow;
        r->ylo = fminf(r->cy, r->dy); r->yhi = fmaxf(r->cy, r->dy);
    }
    return n;
}

/* Group the rows into loops (see Loop): a zero-length row alone (a disc: no winding term), or a chain of
   edges that closes.  A row that starts no closed chain is a loop of its own that is never skipped whole,
   as the winding terms of an open chain need not cancel.  Returns the number of loops. */
static int make_loops(const Row *rows, int n, Loop *loops) {
    int count = 0;
    for (int i = 0; i < n;) {
        int last = i, closed = 1;
        if (rows[i].ee > 0.0f) { /* follow the chain of edges, each starting where the last ended, back to row i */
            while (!(rows[last].dx == rows[i].cx && rows[last].dy == rows[i].cy)) {
                if (last + 1 == n || rows[last + 1].cx != rows[last].dx || rows[last + 1].cy != rows[last].dy) {
                    closed = 0;
                    break;
                }
                last++;
            }
        }
        if (!closed) last = i;
        Loop *l = &loops[count++];
        l->first = i; l->count = last - i + 1; l->closed = closed;
        l->x0 = rows[i].x0; l->x1 = rows[i].x1; l->y0 = rows[i].y0; l->y1 = rows[i].y1;
        for (int j = i + 1; j <= last; j++) {
            l->x0 = fminf(l->x0, rows[j].x0); l->x1 = fmaxf(l->x1, rows[j].x1);
            l->y0 = fminf(l->y0, rows[j].y0); l->y1 = fmaxf(l->y1, rows[j].y1);
        }
        i = last + 1;
    }
    return count;
}

/* One group of eight paths; x and y point at lane b0 of row 0 and rows are `stride` floats apart. */
static vf count_group(const float *x, const float *y, int64_t stride, int64_t P, const Row *rows,
                      const Loop *loops, int n_loops) {
    vf count = splat(0.0f);
    vf ax, ay, bx, by, t_a;
    memcpy(&ax, x, sizeof ax); memcpy(&ay, y, sizeof ay);
    for (int64_t s = 0; s < P; s++) {
        int last_point = s + 1 == P; /* the path's last point is tested on its own, as a point */
        if (last_point) { bx = ax; by = ay; }
        else { memcpy(&bx, x + (s + 1) * stride, sizeof bx); memcpy(&by, y + (s + 1) * stride, sizeof by); }
        vf ux = bx - ax, uy = by - ay, uu = ux * ux + uy * uy;
        vf x0 = vmin(ax, bx), x1 = vmax(ax, bx), y0 = vmin(ay, by), y1 = vmax(ay, by);  /* each lane's segment box */
        for (int l = 0; l < n_loops; l++) {
            const Loop *loop = &loops[l];
            /* No lane's segment comes near the polygon: no near test passes, and each lane's start point
               lies outside the polygon's box by more than the margin, where its winding terms cancel. */
            if (loop->closed && !any(boxes_meet(loop, x0, x1, y0, y1))) continue;
            for (const Row *r = rows + loop->first; r < rows + loop->first + loop->count; r++) {
                int full = any(boxes_meet(r, x0, x1, y0, y1));
                if (!full && !any(in_y_range(r, ay))) continue;
                count += near_point(r, ax, ay, &t_a, full);
                if (full && !last_point) count += near_segment(r, ax, ay, ux, uy, uu, t_a);
            }
        }
        ax = bx; ay = by;
    }
    return count;
}

/* Counts of B paths of P points (lane layout, rows B floats apart) against E rows; 0 on success, -1 without memory. */
int sepso_contact_count(const float *px, const float *py, int64_t P, int64_t B, const float *c, const float *d,
                        const float *reach, const uint8_t *valid, int64_t E, float radius, float tolerance,
                        float margin, float *out) {
    Row *rows = malloc(sizeof(Row) * (E > 0 ? E : 1));
    Loop *loops = malloc(sizeof(Loop) * (E > 0 ? E : 1));
    if (rows == NULL || loops == NULL) { free(rows); free(loops); return -1; }
    int n_loops = make_loops(rows, make_rows(c, d, reach, valid, E, radius, tolerance, margin, rows), loops);
    int64_t full = B - B % LANES;
    for (int64_t b0 = 0; b0 < full; b0 += LANES) {
        vf count = count_group(px + b0, py + b0, B, P, rows, loops, n_loops);
        memcpy(out + b0, &count, sizeof count);
    }
    if (full < B) { /* the last lanes, padded with copies of the last path */
        int64_t left = B - full;
        float *tail = malloc(sizeof(float) * 2 * LANES * P);
        if (tail == NULL) { free(rows); free(loops); return -1; }
        for (int64_t p = 0; p < P; p++)
            for (int64_t i = 0; i < LANES; i++) {
                int64_t b = full + (i < left ? i : left - 1);
                tail[p * LANES + i] = px[p * B + b];
                tail[(P + p) * LANES + i] = py[p * B + b];
            }
        vf count = count_group(tail, tail + P * LANES, LANES, P, rows, loops, n_loops);
        memcpy(out + full, &count, sizeof(float) * left);
        free(tail);
    }
    free(rows);
    free(loops);
    return 0;
}
