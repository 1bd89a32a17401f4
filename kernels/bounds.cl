// Pruned exact scan: the same d0[u] = max over (j, i) of track[j, i + u] - slider[j, i] and
// the same contact point as scan_brute (kernels/scan.cl), evaluating exactly only the slider
// tiles that can hold the maximum.
//
// Tiles. The slider (ny rows of Ls points: the whole slider, or a slab of its rows) is cut
// into fine tiles of p x q points (columns x rows), coarse tiles of KP x KQ fine tiles and
// super tiles of KS x KT coarse tiles; edge tiles are smaller when Ls or ny is not a
// multiple. Fine row block c is rows [c q, min(c q + q, ny)), coarse row block C rows
// [C KQ q, ...). The host (clrough/scan/pruned.py, Tiling) sets the sizes at build time:
// p, q = FINE_X, FINE_Y; KP, KQ = COARSE_X, COARSE_Y; KS, KT = SUPER_X, SUPER_Y (with
// P = KP p, Q = KQ q, PS = KS P, QS = KT Q: COARSE_W, COARSE_H, SUPER_W, SUPER_H of
// kernels/tables.h); RUN, the positions per work-item of bb_scan; and its work counters.
//
// Bounds (upper). For a pair (j, i) of a tile at position u: track[j, i + u] <= T and
// slider[j, i] >= S, where T, S are a maximum of the track and a minimum of the slider over
// sets containing those points. IEEE rounding to nearest is monotone, so
//     fl(T - S) >= fl(track[j, i + u] - slider[j, i]):
// the bound computed in float32 is never below the exact float32 pair it covers, and equals
// it when the sets are single points. That only holds if every subtraction is one correctly
// rounded float32 operation in both paths: build without -cl-fast-relaxed-math,
// -cl-unsafe-math-optimizations, -cl-finite-math-only (they license reassociation and
// approximation) and without -cl-mad-enable; there is no multiply in any bound or pair for
// FMA contraction to fuse with. max/min are exact. Heights are finite with |z| <=
// MAX_ABS_HEIGHT = 1e38 (checked in the column passes below), so no difference overflows or
// is NaN.
//   coarse tile: T = sliding maximum, over the tile's P = KP p columns shifted by u, of the
//                track's column maxima over the coarse row block (wc); S = the tile's minimum.
//                One load and one subtraction per (position, tile).
//   super tile:  KS x KT coarse tiles, the same rectangle bound (ws: window PS = KS P, column
//                maxima over the super row block); its strips (the super row block x one
//                coarse column of tiles: wst, window P) bound their KT coarse tiles.
//   coarse column bound: max over the coarse tile's columns i of (track column maximum over
//                the coarse row block at i + u) - (slider column minimum there at i), 16
//                positions at a time, before its fine tiles.
//   fine tile:   max over the tile's columns i of (track column maximum over the fine row
//                block at i + u) - (slider column minimum over that block at i): p loads,
//                tighter than one rectangle, and only paid for coarse survivors.
// Search: bb_scan below, a branch and bound per position (why it is exact: see there).

#include "tables.h"

// --- per draw: column extremes of both surfaces, tile minima of the slider --------------

// out[c, x] = max (column_max) or min (column_min) of z[j, x] over rows j of block c
// (rows c rows .. c rows + rows - 1, clipped at ny). A work-item does CHUNK (set by the host)
// consecutive columns of one block, row after row: long contiguous reads, and its slice of
// out stays in the L1 cache.
// The first pass over each input surface also counts its heights that are NaN, infinite or
// beyond MAX_ABS_HEIGHT into bad[which] (one atomic per offending work-item): the host's
// input check costs no extra pass over the surfaces.
// OUT_OF_RANGE is also true for NaN (every comparison with a NaN is false).
#define OUT_OF_RANGE(v) (!(MAXV((v), -(v)) <= MAX_ABS_HEIGHT))
#define COLUMN_EXTREME(NAME, OP)                                                            \
__kernel void NAME(__global const float *z, const int nx, const int ny, const int rows,     \
                   __global float *out, __global int *bad, const int which)               \
{                                                                                         \
    const int x0 = get_global_id(0) * CHUNK, c = get_global_id(1);                        \
    if (x0 >= nx || c * rows >= ny) return;                                               \
    const int j0 = c * rows, j1 = min(j0 + rows, ny), x1 = min(x0 + CHUNK, nx);           \
    __global float *o = out + (size_t)c * nx;                                             \
    int16 flag = 0;                                                                       \
    int flag1 = 0;                                                                        \
    for (int j = j0; j < j1; ++j) {                                                       \
        __global const float *row = z + (size_t)j * nx;                                   \
        int x = x0;                                                                       \
        for (; x + 16 <= x1; x += 16) {                                                   \
            const float16 v = GLOAD16(row + x);                                           \
            flag |= OUT_OF_RANGE(v);                                                      \
            GSTORE16(j == j0 ? v : OP(GLOAD16(o + x), v), o + x);                         \
        }                                                                                 \
        for (; x < x1; ++x) {                                                             \
            flag1 |= OUT_OF_RANGE(row[x]);                                                \
            o[x] = j == j0 ? row[x] : OP(o[x], row[x]);                                   \
        }                                                                                 \
    }                                                                                     \
    if (flag1 || any16(flag)) atomic_inc(bad + which);                                    \
}
COLUMN_EXTREME(column_max, MAXV)
COLUMN_EXTREME(column_min, MINV)

// out[r, k] = min a[r, k w .. min(k w + w, n) - 1]: tile minima from column minima.
__kernel void segment_min(__global const float *a, const int n, const int nrows, const int w,
                          __global float *out)
{
    const int k = get_global_id(0), r = get_global_id(1), nseg = (n + w - 1) / w;
    if (k >= nseg || r >= nrows) return;
    __global const float *row = a + (size_t)r * n;
    float m = row[k * w];
    for (int x = k * w + 1; x < min(k * w + w, n); ++x) m = MINV(m, row[x]);
    out[(size_t)r * nseg + k] = m;
}

// Anchor of super tile (AS, CS): a slider point (j, i) holding its minimum smin_s, the first
// in row-major order within the first coarse tile (in row-major order of tiles) holding it.
// It seeds the search with a likely contact (bb_scan below).
__kernel void super_anchors(__global const float *slider, const int Ls, const int ny,
                            __global const float *smin_c, const int ncx, const int ncy,
                            __global const float *smin_s, const int nsx, const int nsy,
                            __global int2 *anchor_s)
{
    const int KS = SUPER_X, KT = SUPER_Y, P = COARSE_W, Q = COARSE_H;
    const int AS = get_global_id(0), CS = get_global_id(1);
    if (AS >= nsx || CS >= nsy) return;
    const float m = smin_s[CS * nsx + AS];
    int A = -1, C = -1;
    for (int c = CS * KT; c < min(CS * KT + KT, ncy) && A < 0; ++c)
        for (int a = AS * KS; a < min(AS * KS + KS, ncx) && A < 0; ++a)
            if (smin_c[c * ncx + a] == m) { A = a; C = c; }
    int2 at = (int2)(C * Q, A * P);
    for (int j = min(C * Q + Q, ny) - 1; j >= C * Q; --j)
        for (int i = min(A * P + P, Ls) - 1; i >= A * P; --i)
            if (slider[(size_t)j * Ls + i] == m) at = (int2)(j, i);
    anchor_s[CS * nsx + AS] = at;
}

// Sliding maximum along rows (van Herk / Gil-Werman, O(1) per element):
//     out[r, v] = max a[r, v .. min(v + w, n) - 1].
// Work-item (k, r) owns segment k = [k w, k w + w): out[v] = max(suffix max of segment k
// from v, prefix max of segment k + 1 up to v + w - 1).
__kernel void sliding_max(__global const float *a, const int n, const int nrows, const int w,
                          __global float *out)
{
    const int k = get_global_id(0), r = get_global_id(1);
    const int v0 = k * w;
    if (v0 >= n || r >= nrows) return;
    __global const float *row = a + (size_t)r * n;
    __global float *dst = out + (size_t)r * n;
    const int v1 = min(v0 + w, n);
    float m = -FLT_MAX;
    for (int v = v1 - 1; v >= v0; --v) {
        m = MAXV(m, row[v]);
        dst[v] = m;
    }
    float pre = -FLT_MAX;
    for (int v = v0 + 1; v < v1; ++v) {
        const int x = v + w - 1;  // runs through segment k + 1 in order
        if (x < n) pre = MAXV(pre, row[x]);
        dst[v] = MAXV(dst[v], pre);
    }
}

// --- the branch-and-bound scan ---------------------------------------------------------
//
// A work-item owns a run of RUN consecutive positions and walks it in groups of 16 (one
// float16 of positions: the bounds of one tile at 16 consecutive u are one contiguous load).
// Per position it keeps the best exact pair found so far, (best, at = j * Ls + i); a pair
// replaces it if greater, or equal with a smaller at, so the final (best, at) is d0 and the
// contact whatever the order of visits. best is always an exact pair, hence <= d0, and a
// tile is visited when its bound >= best (ties kept): every pair equal to d0 is visited.
// Slabs: best starts from prior[u], the maximum of the slabs of smaller rows (-FLT_MAX for
// the first), with at = 0 so that a pair equal to it does not replace it (the earlier slab's
// contact has the smaller j). The result beats the prior only if d0[u] > prior[u]; the host
// keeps the prior otherwise. No real pair is -FLT_MAX (|z| <= MAX_ABS_HEIGHT).
//   seed:   the group's best starts from exact pairs: at the previous group's contacts (the
//           same slider point, and the same track point, at u: d0 is smooth in u on
//           correlated surfaces, so this is already close to d0); the run's first group
//           takes for them the best, at its first position, of the super tiles' anchors
//           (each tile's slider minimum: a likely contact);
//   super:  one bound per (position, super tile), 32 tiles at a time (FOR_EACH_PASSING);
//   strip, coarse: the same rectangle bounds inside a surviving super tile;
//   column: the coarse tile's column bound, then its fine tiles' bounds, then the exact
//           pairs of fine tiles whose bound reaches best.
// No atomics, no lists: each position's result is computed by one work-item, so it is
// deterministic. Work counters per work-item: WORK_<NAME> indexes the counter NAME of the
// host's WORK_COUNTERS (clrough/scan/pruned.py, build options), WORK_COUNTERS their number.

// The search of a group of 16 lanes, positions u0 .. u0 + nl - 1: the surfaces, per lane
// the best exact pair so far (best, at), best as one float16 (lb) and the work counters.
typedef struct {
    __global const float *track, *slider;
    int nx, Ls, ny, u0, nl;
    float best[16];
    uint at[16];
    float16 lb;
    ulong cnt[WORK_COUNTERS];
} group_t;

inline void consider(float v, uint at, float *best, uint *best_at)
{
    if (v > *best || (v == *best && at < *best_at)) {
        *best = v;
        *best_at = at;
    }
}

// Lane v considers the pair of slider point (j, i), if i is a slider column.
inline void consider_point(group_t *G, int v, int j, int i)
{
    if (i < 0 || i >= G->Ls) return;
    const int u = G->u0 + v;
    consider(G->track[(size_t)j * G->nx + i + u] - G->slider[(size_t)j * G->Ls + i],
             (uint)j * G->Ls + i, &G->best[v], &G->at[v]);
    ++G->cnt[WORK_EXACT_PAIRS];
}

// The group at positions u0 .. u0 + nl - 1, its best from the prior.
inline void start_group(group_t *G, __global const float *prior, int u0, int nl)
{
    G->u0 = u0;
    G->nl = nl;
    for (int v = 0; v < 16; ++v) {
        G->best[v] = v < nl ? prior[u0 + v] : -FLT_MAX;
        G->at[v] = 0;
    }
}

// The run's first group: lane 0 considers the super tiles' anchors; returns its best's
// slider point, the seed of every lane.
inline uint best_anchor(group_t *G, const tables_t *T, __global const int2 *anchor_s)
{
    for (int t = 0; t < T->nsx * T->nsy; ++t)
        consider_point(G, 0, anchor_s[t].x, anchor_s[t].y);
    return G->at[0];
}

// Every lane considers the contacts prev[n] found at positions prev_u0 + n, each as the same
// slider point and as the one that meets the same track point.
inline void seed(group_t *G, const uint *prev, int prev_n, int prev_u0)
{
    for (int v = 0; v < G->nl; ++v)
        for (int n = 0; n < prev_n; ++n) {
            const int j = prev[n] / G->Ls, i = prev[n] % G->Ls;
            consider_point(G, v, j, i);
            consider_point(G, v, j, i + prev_u0 + n - (G->u0 + v));
        }
}

// Per lane, whether the rectangle bound of a tile (its level's window table win at row r and
// column x, its minimum smin) reaches best.
inline int16 reaches(const group_t *G, __global const float *win, int r, int x, float smin)
{
    return bound16(win + (size_t)r * G->nx + x + G->u0, G->nl, smin) >= G->lb;
}

// Lane v evaluates every pair of the fine tile with corner (j0, i0). Its best is kept in
// registers meanwhile: a store into G could alias G's int fields, reloaded after each.
inline void max_fine_pairs(group_t *G, int v, int j0, int i0)
{
    const int nx = G->nx, Ls = G->Ls, u = G->u0 + v;
    const int i1 = min(i0 + FINE_X, Ls), j1 = min(j0 + FINE_Y, G->ny);
    float best = G->best[v];
    uint at = G->at[v];
    for (int j = j0; j < j1; ++j) {
        __global const float *t = G->track + (size_t)j * nx + u;
        __global const float *s = G->slider + (size_t)j * Ls;
        for (int i = i0; i < i1; ++i) consider(t[i] - s[i], (uint)j * Ls + i, &best, &at);
    }
    G->best[v] = best;
    G->at[v] = at;
    G->cnt[WORK_EXACT_PAIRS] += (ulong)(i1 - i0) * (j1 - j0);
}

// Fine tile (a, c): its column bound, then the exact pairs of the lanes it reaches.
inline void max_fine_tile(group_t *G, const tables_t *T, int a, int c)
{
    const float16 fb = column_bound16(T->tcol + (size_t)c * G->nx + G->u0,
                                      T->scol + (size_t)c * G->Ls, a * FINE_X,
                                      min(a * FINE_X + FINE_X, G->Ls), G->nl, 0, 0);
    if (!any16(fb >= G->lb)) return;
    float fs[16];
    STORE16(fb, fs);
    for (int v = 0; v < G->nl; ++v) {
        if (!(fs[v] >= G->best[v])) continue;
        ++G->cnt[WORK_FINE_VISITS];
        max_fine_pairs(G, v, c * FINE_Y, a * FINE_X);
    }
    G->lb = LOAD16(G->best);
}

inline ulong lanes_set(int16 m)
{
    int lanes[16];
    *(intu16 *)lanes = m;
    ulong n = 0;
    for (int v = 0; v < 16; ++v) n += lanes[v] != 0;
    return n;
}

// Coarse tile (A, C): its column bound, then its fine tiles.
inline void max_coarse_tile(group_t *G, const tables_t *T, int A, int C)
{
    const int16 m = column_bound16(T->tcol_c + (size_t)C * G->nx + G->u0,
                                   T->scol_c + (size_t)C * G->Ls, A * COARSE_W,
                                   min(A * COARSE_W + COARSE_W, G->Ls), G->nl, 0, 0) >= G->lb;
    if (!any16(m)) return;
    G->cnt[WORK_COARSE_VISITS] += lanes_set(m);
    for (int c = C * COARSE_Y; c < min((C + 1) * COARSE_Y, T->nfy); ++c)
        for (int a = A * COARSE_X; a < min((A + 1) * COARSE_X, T->nfx); ++a)
            max_fine_tile(G, T, a, c);
}

// Super tile (AS, CS), if its bound still reaches some lane's best: its strips, their coarse
// tiles' rectangle bounds, and the coarse tiles those reach.
inline void max_super_tile(group_t *G, const tables_t *T, int AS, int CS)
{
    const int16 pass = reaches(G, T->ws, CS, AS * SUPER_W, T->smin_s[CS * T->nsx + AS]);
    if (!any16(pass)) return;  // best has risen since
    G->cnt[WORK_SUPER_VISITS] += lanes_set(pass);
    const int C0 = CS * SUPER_Y, C1 = min(C0 + SUPER_Y, T->ncy);
    for (int A = AS * SUPER_X; A < min((AS + 1) * SUPER_X, T->ncx); ++A) {
        if (STRIPS && !any16(reaches(G, T->wst, CS, A * COARSE_W, T->smin_st[CS * T->ncx + A])))
            continue;
        G->cnt[WORK_COARSE_BOUNDS] += (ulong)G->nl * (C1 - C0);
        for (int C = C0; C < C1; ++C)
            if (any16(reaches(G, T->wc, C, A * COARSE_W, T->smin_c[C * T->ncx + A])))
                max_coarse_tile(G, T, A, C);
    }
}

// The group's search, from its seeded best: every super tile whose bound reaches it. Lanes
// past nl never pass: best = FLT_MAX, bounds -FLT_MAX.
inline void search(group_t *G, const tables_t *T)
{
    for (int v = G->nl; v < 16; ++v) G->best[v] = FLT_MAX;
    G->lb = LOAD16(G->best);
    for (int CS = 0; CS < T->nsy; ++CS)
        FOR_EACH_PASSING(AS, 0, T->nsx,
                         any16(reaches(G, T->ws, CS, AS * SUPER_W, T->smin_s[CS * T->nsx + AS])),
                         max_super_tile(G, T, AS, CS));
}

// d0 (-0 as +0) and contacts (i, j) of the group's positions; their slider points into prev.
inline void store_group(const group_t *G, __global float *d0, __global int *contact,
                        uint *prev)
{
    for (int v = 0; v < G->nl; ++v) {
        const int u = G->u0 + v;
        d0[u] = G->best[v] + 0.0f;
        contact[2 * u] = (int)(G->at[v] % (uint)G->Ls);
        contact[2 * u + 1] = (int)(G->at[v] / (uint)G->Ls);
        prev[v] = G->at[v];
    }
}

// anchor_s: a slider point per super tile (super_anchors); prior: per position, the earlier
// slabs' maximum; work: the counters of work-item g at work[g * WORK_COUNTERS ...].
__kernel void bb_scan(__global const float *track, const int nx,
                      __global const float *slider, const int Ls, const int ny, TABLE_PARAMS,
                      __global const int2 *anchor_s, __global const float *prior,
                      const int npos, __global float *d0, __global int *contact,
                      __global ulong *work)
{
    const int g = get_global_id(0), ubeg = g * RUN;
    if (ubeg >= npos) return;
    const int uend = min(ubeg + RUN, npos);
    const tables_t T = TABLES_OF_PARAMS;
    group_t G = {track, slider, nx, Ls, ny};
    uint prev[16];
    int prev_n = 1;
    for (int u0 = ubeg; u0 < uend; u0 += 16) {
        start_group(&G, prior, u0, min(16, uend - u0));
        if (u0 == ubeg) prev[0] = best_anchor(&G, &T, anchor_s);
        seed(&G, prev, prev_n, u0 == ubeg ? u0 : u0 - 16);
        search(&G, &T);
        store_group(&G, d0, contact, prev);
        prev_n = G.nl;
    }
    for (int k = 0; k < WORK_COUNTERS; ++k) work[WORK_COUNTERS * g + k] = G.cnt[k];
}
