/* The exact contact counts of geometry.py on CPU, skipping what provably cannot touch.

   Same inputs and the same float arithmetic as the tensor expressions (compiled with
   -ffp-contract=off, so no product is fused into an addition), so the counts are equal:
   paths in lane layout px, py (P, B), B paths of P points; E obstacle rows c -> d with a
   per-row reach; the robot radius; the count (B,) written to out.
   - sepso_contact_count: contact_count_lanes without the map (the obstacles as they are);
   - sepso_predicted_contact_count: predicted_contact_count_lanes, given each point's time
     t (P, B), clamped to the horizon: each row's obstacle moves at its velocity up to the
     horizon and stands there after it, so the path is tested in its frame (p - v t), with
     the clearance radius + spread t of each segment's later end; a segment that starts
     before `near` seconds (and the last point, if reached by then) counts twice.

   Paths go eight at a time (one SIMD register of floats), the groups of eight shared among the
   threads the caller allows (torch's intra-op thread count).  A row is tested in full only
   where its own box, grown by its largest reach and a margin, meets the box of at least one
   of the eight segments: a pair further apart can neither cross nor come within reach (each
   near test compares a squared distance that the margin keeps far from its bound).  A
   segment whose box misses a polygon's grown box counts nothing against it: its near tests
   all fail, and its start point lies outside the box, where the winding terms of the edges
   cancel.  So each segment of a group is first tested against every polygon's box, and the
   segments that meet a polygon, from any groups, are packed eight at a time for its row
   tests (where few of a group's lanes meet, as in a crowd of small obstacles), or the group
   is tested as it is where most do.  The counts are sums of small integers, exact in any
   order, so they do not depend on which paths share a register or a thread.
   Elsewhere the winding term of a segment's start point is exactly 0 wherever that point's
   y lies outside the row's y range, as its two comparisons on y are then false.  Padding
   rows (valid == 0) add nothing in the expression and are left out. */

#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define LANES 8
typedef float vf __attribute__((vector_size(LANES * sizeof(float))));
typedef int32_t vi __attribute__((vector_size(LANES * sizeof(float))));

typedef struct {
    float cx, cy, dx, dy, ex, ey, ee;
    float extra;          /* what its reach adds to the clearance: reach + tolerance */
    float vx, vy;         /* its obstacle's velocity (prediction) */
    float x0, x1, y0, y1; /* the row's box grown by its largest reach and the margin */
    float ylo, yhi;       /* the row's own y range (winding) */
} Row;

/* A run of rows: a polygon's edges when `closed` (a chain back to its first vertex, one velocity), or a disc's row. */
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

/* How an evaluation moves the rows: none (the scene as it is), or the prediction's. */
typedef struct {
    const float *t;   /* (P, B) each point's time, lane layout as the paths; NULL: no motion */
    float radius, spread, near;
} Motion;

/* The squared reach of row r at clearance cl, as the expression forms it: (cl + (reach + tolerance))^2. */
static inline vf reach2_at(const Row *r, vf cl) { vf reach = cl + splat(r->extra); return reach * reach; }

/* Point o against row r: within reach (1 or 0) plus its winding term (+1, -1 or 0); t is returned for the crossing test. */
static inline vf near_point(const Row *r, vf ox, vf oy, vf reach2, vf *t_out, int full) {
    vf ocx = ox - splat(r->cx), ocy = oy - splat(r->cy);
    vf ex = splat(r->ex), ey = splat(r->ey);
    vf t = ex * ocy - ey * ocx;
    *t_out = t;
    vf cy = splat(r->cy), dy = splat(r->dy);
    vi up = (cy <= oy) & (dy > oy) & (t > splat(0.0f));
    vi down = (dy <= oy) & (cy > oy) & (t < splat(0.0f));
    vf term = as_unit(up) - as_unit(down);
    if (!full) return term;
    vf ee = splat(r->ee);
    vf dot = ex * ocx + ey * ocy;
    vi on_line = (t * t <= reach2 * ee) & (dot >= splat(0.0f)) & (dot <= ee);
    if (!(r->ee > 0.0f)) on_line = (vi)splat(0.0f);
    vi near = on_line | (ocx * ocx + ocy * ocy <= reach2);
    return as_unit(near) + term;
}

/* Segments a -> a + u of eight paths against row r: proper crossing or the row's start vertex within reach of the interior. */
static inline vf near_segment(const Row *r, vf ax, vf ay, vf ux, vf uy, vf uu, vf reach2, vf t_a) {
    vf acx = splat(r->cx) - ax, acy = splat(r->cy) - ay;
    vf ex = splat(r->ex), ey = splat(r->ey);
    vf s_c = ux * acy - uy * acx;
    vf k = ux * ey - uy * ex;
    vf zero = splat(0.0f);
    vi proper = (s_c * (s_c + k) < zero) & (t_a * (t_a - k) < zero);
    vf dot_c = ux * acx + uy * acy;
    vi near_c = (s_c * s_c <= reach2 * uu) & (dot_c >= zero) & (dot_c <= uu) & (uu > zero);
    return as_unit(proper | near_c);
}

/* Lanes whose box [x0, x1] x [y0, y1] meets the grown box of a row or loop `r`. */
#define boxes_meet(r, x0, x1, y0, y1) \
    (((x0) <= splat((r)->x1)) & (splat((r)->x0) <= (x1)) & ((y0) <= splat((r)->y1)) & (splat((r)->y0) <= (y1)))

/* Lanes whose point y lies in row r's y range (elsewhere its winding term is exactly 0). */
static inline vi in_y_range(const Row *r, vf oy) { return (oy >= splat(r->ylo)) & (oy <= splat(r->yhi)); }

/* The valid rows, with their boxes grown by `largest` clearance (the radius, plus spread times horizon
   with prediction) plus each row's reach and the margin; v is (E, 2) or NULL.  Returns their count. */
static int make_rows(const float *c, const float *d, const float *reach, const uint8_t *valid, const float *v,
                     int64_t E, float largest, float tolerance, float margin, Row *rows) {
    int n = 0;
    for (int64_t e = 0; e < E; e++) {
        if (!valid[e]) continue;
        Row *r = &rows[n++];
        r->cx = c[2 * e]; r->cy = c[2 * e + 1]; r->dx = d[2 * e]; r->dy = d[2 * e + 1];
        r->ex = r->dx - r->cx; r->ey = r->dy - r->cy;
        r->ee = r->ex * r->ex + r->ey * r->ey;
        r->extra = reach[e] + tolerance;
        r->vx = v ? v[2 * e] : 0.0f; r->vy = v ? v[2 * e + 1] : 0.0f;
        float scale = fmaxf(fmaxf(fabsf(r->cx), fabsf(r->cy)), fmaxf(fabsf(r->dx), fabsf(r->dy)));
        float grow = largest + r->extra + margin * (1.0f + scale);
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
                const Row *next = &rows[last + 1];
                if (last + 1 == n || next->cx != rows[last].dx || next->cy != rows[last].dy
                    || next->vx != rows[i].vx || next->vy != rows[i].vy) {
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

static inline vf load(const float *p) { vf v; memcpy(&v, p, sizeof v); return v; }

/* A group with at least this many lanes meeting a polygon is tested as it is, not packed (measured on the
   paper and crowded scenes: 4 is the fastest of 2-6 on both). */
#define DIRECT_LANES 4

/* Up to eight (path, segment) pairs that meet one loop, gathered across lane groups so that the row tests run
   on full registers: of a group of eight consecutive paths, few lanes come near a given obstacle (on the
   crowded scene about two in eight meet a loop's box, on the paper's about three).  Each pair is kept in
   its obstacle's frame, with its clearance, its weight (1, or 2 when near) and its path. */
typedef struct {
    float ax[LANES], ay[LANES], bx[LANES], by[LANES], cl[LANES], wt[LANES];
    int64_t path[LANES];
    int n;
} Pack;

/* Add lane i of a segment (a -> b, clearance, weight) of path `path` to the pack. */
static inline void pack_lane(Pack *k, int i, vf ax, vf ay, vf bx, vf by, vf cl, vf wt, int64_t path) {
    int j = k->n++;
    k->ax[j] = ax[i]; k->ay[j] = ay[i]; k->bx[j] = bx[i]; k->by[j] = by[i];
    k->cl[j] = cl[i]; k->wt[j] = wt[i]; k->path[j] = path;
}

/* The row tests of segments a -> b of eight lanes (points where last_point) against the `count` rows from
   `first`, at clearance cl: each lane's contact count with that loop. */
static vf count_rows(vf ax, vf ay, vf bx, vf by, vf cl, const Row *first, int count, int last_point) {
    vf x0 = vmin(ax, bx), x1 = vmax(ax, bx), y0 = vmin(ay, by), y1 = vmax(ay, by), t_a; /* lane boxes */
    vf ux = bx - ax, uy = by - ay, uu = ux * ux + uy * uy, term = splat(0.0f);
    for (const Row *r = first; r < first + count; r++) {
        int full = any(boxes_meet(r, x0, x1, y0, y1));
        if (!full && !any(in_y_range(r, ay))) continue;
        vf reach2 = reach2_at(r, cl);
        term += near_point(r, ax, ay, reach2, &t_a, full);
        if (full && !last_point) term += near_segment(r, ax, ay, ux, uy, uu, reach2, t_a);
    }
    return term;
}

/* The pack's row tests, added to each pair's path in out; then the pack is empty.  Lanes past its pairs are
   copies of its first pair, counted but not added. */
static void count_pack(Pack *k, const Row *first, int count, int last_point, float *out) {
    for (int j = k->n; j < LANES; j++) {
        k->ax[j] = k->ax[0]; k->ay[j] = k->ay[0]; k->bx[j] = k->bx[0]; k->by[j] = k->by[0]; k->cl[j] = k->cl[0];
    }
    vf term = count_rows(load(k->ax), load(k->ay), load(k->bx), load(k->by), load(k->cl), first, count, last_point);
    for (int j = 0; j < k->n; j++) out[k->path[j]] += term[j] * k->wt[j];
    k->n = 0;
}

/* Add the counts of lane groups first, first + step, ... below `end` (eight paths each) to out, with one pack
   per loop in `packs`.  x, y (and m->t) point at path 0 of point 0, points are `stride` floats apart.  Each
   segment of each group is tested against every loop's grown box (for an open chain's row: its box or its y
   range); the lanes that meet are packed, or where most of the group meets, the group is tested as it is.
   The others count nothing (see the top of the file). */
static void count_groups_packed(const float *x, const float *y, int64_t stride, int64_t P, int64_t first,
                                int64_t step, int64_t end, const Row *rows, const Loop *loops, int n_loops,
                                const Motion *m, Pack *packs, float *out) {
    for (int l = 0; l < n_loops; l++) packs[l].n = 0;
    for (int64_t s = 0; s < P; s++) {
        int last_point = s + 1 == P; /* the path's last point is tested on its own, as a point */
        if (last_point) /* the segments' packs first: a pack holds segments or points, not both */
            for (int l = 0; l < n_loops; l++) if (packs[l].n) count_pack(&packs[l], rows + loops[l].first, loops[l].count, 0, out);
        int64_t a = s * stride, b = last_point ? a : a + stride;
        for (int64_t g = first; g < end; g += step) {
            int64_t b0 = g * LANES;
            vf ax = load(x + a + b0), ay = load(y + a + b0), bx = load(x + b + b0), by = load(y + b + b0);
            /* The clearance of a segment is its later end's; one that starts before `near` counts twice. */
            vf cl = splat(m->radius), wt = splat(1.0f), ta = splat(0.0f), tb = ta;
            if (m->t) {
                ta = load(m->t + a + b0); tb = load(m->t + b + b0);
                cl = splat(m->radius) + splat(m->spread) * tb;
                wt = splat(1.0f) + as_unit(ta < splat(m->near));
            }
            vf qax = ax, qay = ay, qbx = bx, qby = by;
            vf x0 = vmin(qax, qbx), x1 = vmax(qax, qbx), y0 = vmin(qay, qby), y1 = vmax(qay, qby); /* lane boxes */
            for (int l = 0; l < n_loops; l++) {
                const Loop *loop = &loops[l];
                const Row *row = rows + loop->first;
                if (m->t) { /* the segment in this obstacle's frame */
                    qax = ax - splat(row->vx) * ta; qay = ay - splat(row->vy) * ta;
                    qbx = bx - splat(row->vx) * tb; qby = by - splat(row->vy) * tb;
                    x0 = vmin(qax, qbx); x1 = vmax(qax, qbx); y0 = vmin(qay, qby); y1 = vmax(qay, qby);
                }
                vi meets = loop->closed ? boxes_meet(loop, x0, x1, y0, y1)
                                        : boxes_meet(row, x0, x1, y0, y1) | in_y_range(row, qay);
                if (!any(meets)) continue;
                int n = 0;
                for (int i = 0; i < LANES; i++) n += meets[i] != 0;
                if (n >= DIRECT_LANES) { /* lanes that do not meet count nothing: test the group as it is */
                    vf sum = load(out + b0) + count_rows(qax, qay, qbx, qby, cl, row, loop->count, last_point) * wt;
                    memcpy(out + b0, &sum, sizeof sum);
                    continue;
                }
                Pack *k = &packs[l];
                for (int i = 0; i < LANES; i++) {
                    if (!meets[i]) continue;
                    pack_lane(k, i, qax, qay, qbx, qby, cl, wt, b0 + i);
                    if (k->n == LANES) count_pack(k, row, loop->count, last_point, out);
                }
            }
        }
    }
    for (int l = 0; l < n_loops; l++) if (packs[l].n) count_pack(&packs[l], rows + loops[l].first, loops[l].count, 1, out);
}

/* What one thread of a call counts: lane groups first, first + step, ... below `full` (eight paths each). */
typedef struct {
    const float *px, *py;
    int64_t P, B, full, first, step;
    const Row *rows;
    const Loop *loops;
    int n_loops;
    const Motion *m;
    Pack *packs; /* n_loops for each thread of the call, this share's first */
    float *out;
} Share;

static void *count_share(void *arg) {
    const Share *w = arg;
    for (int64_t g = w->first; g * LANES < w->full; g += w->step) memset(w->out + g * LANES, 0, sizeof(vf));
    count_groups_packed(w->px, w->py, w->B, w->P, w->first, w->step, w->full / LANES, w->rows, w->loops, w->n_loops,
                        w->m, w->packs, w->out);
    return NULL;
}

/* A pool of worker threads kept between calls (starting a thread costs 50-70 us here, about a fifth of a
   paper-scene count).  One call uses it at a time; a call that finds it busy counts on its own thread.  A
   forked child starts with an empty pool, as it has none of its parent's threads. */
#define MIN_GROUPS_PER_THREAD 32
#define MAX_THREADS 64
static struct {
    pthread_mutex_t use;            /* held by the call that uses the pool */
    pthread_mutex_t lock;           /* guards what follows */
    pthread_cond_t go, done;
    int workers;                    /* threads started */
    long generation;                /* one per job posted */
    int pending;                    /* shares of the current job not yet counted */
    const Share *shares;            /* the current job: share i + 1 goes to worker i; none between jobs, so a */
    int n_shares;                   /* worker started after a job (its generation unseen) finds nothing to do */
} pool = {PTHREAD_MUTEX_INITIALIZER, PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER, PTHREAD_COND_INITIALIZER,
          0, 0, 0, NULL, 0};

static void *worker(void *arg) {
    int index = (int)(intptr_t)arg;
    long seen = 0;
    pthread_mutex_lock(&pool.lock);
    for (;;) {
        while (pool.generation == seen) pthread_cond_wait(&pool.go, &pool.lock);
        seen = pool.generation;
        if (index + 1 >= pool.n_shares) continue;
        const Share *mine = &pool.shares[index + 1];
        pthread_mutex_unlock(&pool.lock);
        count_share((void *)mine);
        pthread_mutex_lock(&pool.lock);
        if (--pool.pending == 0) pthread_cond_signal(&pool.done);
    }
    return NULL;
}

static void empty_pool_in_child(void) {
    pthread_mutex_init(&pool.use, NULL);
    pthread_mutex_init(&pool.lock, NULL);
    pthread_cond_init(&pool.go, NULL);
    pthread_cond_init(&pool.done, NULL);
    pool.workers = 0;
    pool.pending = 0;
    pool.shares = NULL;
    pool.n_shares = 0;
}

static void register_fork_handler(void) { pthread_atfork(NULL, NULL, empty_pool_in_child); }

/* Start workers until there are `wanted` (called with pool.use held); returns how many of them there are. */
static int grow_pool(int wanted) {
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, register_fork_handler);
    while (pool.workers < wanted) {
        pthread_t id;
        pthread_attr_t attr;
        pthread_attr_init(&attr);
        pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
        int failed = pthread_create(&id, &attr, worker, (void *)(intptr_t)pool.workers);
        pthread_attr_destroy(&attr);
        if (failed) break;
        pool.workers++;
    }
    return pool.workers < wanted ? pool.workers : wanted;
}

/* Split the full lane groups among up to `threads` threads, this one included; each group's count is its own, so
   the counts do not depend on the split.  Fewer than MIN_GROUPS_PER_THREAD groups a thread run on this one alone. */
/* How many threads a call of `groups` lane groups asks for: one per MIN_GROUPS_PER_THREAD, at most `threads`. */
static int threads_for(int64_t groups, int threads) {
    int64_t wanted = groups / MIN_GROUPS_PER_THREAD;
    int n = (int)(wanted < threads ? wanted : threads);
    return n < 1 ? 1 : n > MAX_THREADS ? MAX_THREADS : n;
}

static void count_groups(const Share *all, int threads) {
    int n = threads_for(all->full / LANES, threads);
    if (n < 2 || pthread_mutex_trylock(&pool.use) != 0) { count_share((void *)all); return; }
    n = 1 + grow_pool(n - 1);
    Share shares[MAX_THREADS];
    for (int i = 0; i < n; i++) {
        shares[i] = *all;
        shares[i].first = i;
        shares[i].step = n;
        shares[i].packs = all->packs + i * all->n_loops;
    }
    pthread_mutex_lock(&pool.lock);
    pool.shares = shares;
    pool.n_shares = n;
    pool.pending = n - 1;
    pool.generation++;
    pthread_cond_broadcast(&pool.go);
    pthread_mutex_unlock(&pool.lock);
    count_share(&shares[0]);
    pthread_mutex_lock(&pool.lock);
    while (pool.pending > 0) pthread_cond_wait(&pool.done, &pool.lock);
    pool.shares = NULL; /* the job's shares live in this frame */
    pool.n_shares = 0;
    pthread_mutex_unlock(&pool.lock);
    pthread_mutex_unlock(&pool.use);
}

/* Counts of B paths of P points (lane layout, rows B floats apart) against E rows, on up to `threads` threads;
   0 on success, -1 without memory. */
static int count_all(const float *px, const float *py, int64_t P, int64_t B, const float *c, const float *d,
                     const float *reach, const uint8_t *valid, const float *v, int64_t E, float largest,
                     float tolerance, float margin, const Motion *m, int threads, float *out) {
    Row *rows = malloc(sizeof(Row) * (E > 0 ? E : 1));
    Loop *loops = malloc(sizeof(Loop) * (E > 0 ? E : 1));
    float *tail = malloc(sizeof(float) * 3 * LANES * P);
    if (rows == NULL || loops == NULL || tail == NULL) { free(rows); free(loops); free(tail); return -1; }
    int n_loops = make_loops(rows, make_rows(c, d, reach, valid, v, E, largest, tolerance, margin, rows), loops);
    int64_t full = B - B % LANES;
    /* One pack per loop for each thread the call may use (the padded capacity can be many times the loops). */
    Pack *packs = malloc(sizeof(Pack) * (n_loops > 0 ? n_loops : 1) * threads_for(full / LANES, threads));
    if (packs == NULL) { free(rows); free(loops); free(tail); return -1; }
    Share all = {px, py, P, B, full, 0, 1, rows, loops, n_loops, m, packs, out};
    count_groups(&all, threads);
    if (full < B) { /* the last lanes, padded with copies of the last path */
        int64_t left = B - full;
        for (int64_t p = 0; p < P; p++)
            for (int64_t i = 0; i < LANES; i++) {
                int64_t b = full + (i < left ? i : left - 1);
                tail[p * LANES + i] = px[p * B + b];
                tail[(P + p) * LANES + i] = py[p * B + b];
                tail[(2 * P + p) * LANES + i] = m->t ? m->t[p * B + b] : 0.0f;
            }
        Motion at = *m;
        if (m->t) at.t = tail + 2 * P * LANES;
        float count[LANES] = {0};
        count_groups_packed(tail, tail + P * LANES, LANES, P, 0, 1, 1, rows, loops, n_loops, &at, packs, count);
        memcpy(out + full, count, sizeof(float) * left);
    }
    free(rows);
    free(loops);
    free(tail);
    free(packs);
    return 0;
}

int sepso_contact_count(const float *px, const float *py, int64_t P, int64_t B, const float *c, const float *d,
                        const float *reach, const uint8_t *valid, int64_t E, float radius, float tolerance,
                        float margin, int threads, float *out) {
    Motion none = {NULL, radius, 0.0f, 0.0f};
    return count_all(px, py, P, B, c, d, reach, valid, NULL, E, radius, tolerance, margin, &none, threads, out);
}

/* t (P, B) each point's time, clamped to the horizon (so no clearance exceeds radius + spread horizon); v (E, 2)
   the rows' velocities; contacts of segments that start before `near` seconds count twice. */
int sepso_predicted_contact_count(const float *px, const float *py, const float *t, int64_t P, int64_t B,
                                  const float *c, const float *d, const float *reach, const uint8_t *valid,
                                  const float *v, int64_t E, float radius, float spread, float horizon,
                                  float near, float tolerance, float margin, int threads, float *out) {
    Motion moving = {t, radius, spread, near};
    float largest = radius + spread * horizon;
    return count_all(px, py, P, B, c, d, reach, valid, v, E, largest > radius ? largest : radius, tolerance, margin,
                     &moving, threads, out);
}
