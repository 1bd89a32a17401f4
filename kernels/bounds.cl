// Pruned exact scan: the same d0[u] = max over (j, i) of track[j, i + u] - slider[j, i] and
// the same contact point as scan_brute (kernels/scan.cl), evaluating exactly only the slider
// tiles that can hold the maximum.
//
// Tiles. The slider (ny rows of Ls points: the whole slider, or a slab of its rows) is cut
// into fine tiles of p x q points (columns x rows), coarse tiles of KP x KQ fine tiles and
// super tiles of KS x KT coarse tiles; edge tiles are smaller when Ls or ny is not a
// multiple. Fine row block c is rows [c q, min(c q + q, ny)), coarse row block C rows
// [C KQ q, ...). The host (clrough/scan/pruned.py, Tiling) sets the sizes at build time:
// p, q = FINE_X, FINE_Y; KP, KQ = COARSE_X, COARSE_Y; KS, KT = SUPER_X, SUPER_Y; and RUN,
// the positions per work-item of bb_scan.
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

#include "vec16.h"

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
    const int KS = SUPER_X, KT = SUPER_Y, P = COARSE_X * FINE_X, Q = COARSE_Y * FINE_Y;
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
// A work-item owns a run of `run` consecutive positions and walks it in groups of 16 (one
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
//   super:  one bound per (position, super tile); the tiles that some lane reaches are found
//           32 at a time without a branch per tile, so their loads overlap (most fail, and a
//           branch per tile stalls on each load);
//   strip, coarse: the same rectangle bounds inside a surviving super tile;
//   column: the coarse tile's column bound, then its fine tiles' bounds, then the exact
//           pairs of fine tiles whose bound reaches best.
// No atomics, no lists: each position's result is computed by one work-item, so it is
// deterministic. Work counters per work-item (cnt): exact pairs (seeds included), lanes
// passing a coarse column bound, fine tiles evaluated exactly (per lane), lanes passing a
// super-tile bound, lanes whose coarse rectangle bound was computed.
enum { PAIRS, COARSE_VISITS, FINE_VISITS, SUPER_VISITS, COARSE_BOUNDS, COUNTERS };

inline void consider(float v, uint at, float *best, uint *best_at)
{
    if (v > *best || (v == *best && at < *best_at)) {
        *best = v;
        *best_at = at;
    }
}

// The pair of slider point (j, i) at position u, if i is a slider column; returns the
// number of pairs evaluated (0 or 1).
inline int consider_point(__global const float *track, int nx, __global const float *slider,
                          int Ls, int u, int j, int i, float *best, uint *best_at)
{
    if (i < 0 || i >= Ls) return 0;
    consider(track[(size_t)j * nx + i + u] - slider[(size_t)j * Ls + i], (uint)j * Ls + i,
             best, best_at);
    return 1;
}

// Every pair of the fine tile with corner (j0, i0) at position u; returns their number.
inline ulong exact_tile(__global const float *track, int nx, __global const float *slider,
                        int Ls, int ny, int u, int j0, int i0, int p, int q, float *best,
                        uint *best_at)
{
    const int i1 = min(i0 + p, Ls), j1 = min(j0 + q, ny);
    for (int j = j0; j < j1; ++j) {
        __global const float *t = track + (size_t)j * nx + u;
        __global const float *s = slider + (size_t)j * Ls;
        for (int i = i0; i < i1; ++i)
            consider(t[i] - s[i], (uint)j * Ls + i, best, best_at);
    }
    return (ulong)(i1 - i0) * (j1 - j0);
}

inline ulong lanes_set(int16 m)
{
    int lanes[16];
    *(intu16 *)lanes = m;
    ulong n = 0;
    for (int v = 0; v < 16; ++v) n += lanes[v] != 0;
    return n;
}

// Max over columns i in [i0, i1) of tc[i + v] - sc[i], lanes v < nl (-FLT_MAX past them):
// the column bound of a tile, tc and sc its row block's track maxima (from u0) and slider
// minima.
inline float16 column_bound16(__global const float *tc, __global const float *sc, int i0,
                              int i1, int nl)
{
    float16 b = (float16)(-FLT_MAX);
    if (nl == 16) {
        for (int i = i0; i < i1; ++i) b = MAXV(b, GLOAD16(tc + i) - (float16)(sc[i]));
        return b;
    }
    float tmp[16];
    for (int v = 0; v < 16; ++v) {
        float m = -FLT_MAX;
        if (v < nl)
            for (int i = i0; i < i1; ++i) m = MAXV(m, tc[i + v] - sc[i]);
        tmp[v] = m;
    }
    return LOAD16(tmp);
}

// Coarse tile (A, C) at positions u0 .. u0 + nl - 1: its column bound, then its fine tiles'
// bounds, then the exact pairs of the fine tiles whose bound reaches best.
inline void coarse_tile(__global const float *track, int nx, __global const float *slider,
                        int Ls, int ny, __global const float *tcol_c,
                        __global const float *scol_c, __global const float *tcol,
                        __global const float *scol, int p, int q, int nfx, int nfy, int KP,
                        int KQ, int A, int C, int u0, int nl, float *best, uint *best_at,
                        float16 *lb, ulong *cnt)
{
    const int P = KP * p;
    const int16 m = column_bound16(tcol_c + (size_t)C * nx + u0, scol_c + (size_t)C * Ls,
                                   A * P, min((A + 1) * P, Ls), nl) >= *lb;
    if (!any16(m)) return;
    cnt[COARSE_VISITS] += lanes_set(m);
    const int a1 = min((A + 1) * KP, nfx), c1 = min((C + 1) * KQ, nfy);
    for (int c = C * KQ; c < c1; ++c) {
        __global const float *tc = tcol + (size_t)c * nx + u0;
        __global const float *sc = scol + (size_t)c * Ls;
        for (int a = A * KP; a < a1; ++a) {
            const float16 fb = column_bound16(tc, sc, a * p, min(a * p + p, Ls), nl);
            if (!any16(fb >= *lb)) continue;
            float fs[16];
            STORE16(fb, fs);
            for (int v = 0; v < nl; ++v) {
                if (!(fs[v] >= best[v])) continue;
                ++cnt[FINE_VISITS];
                cnt[PAIRS] += exact_tile(track, nx, slider, Ls, ny, u0 + v, c * q, a * p, p,
                                         q, best + v, best_at + v);
            }
            *lb = LOAD16(best);
        }
    }
}

__kernel void bb_scan(__global const float *track, const int nx,
                      __global const float *slider, const int Ls, const int ny,
                      __global const float *prior,
                      __global const float *ws, __global const float *smin_s,
                      __global const int2 *anchor_s, const int nsx, const int nsy,
                      __global const float *wst, __global const float *smin_st,
                      __global const float *wc, __global const float *smin_c,
                      const int ncx, const int ncy,
                      __global const float *tcol_c, __global const float *scol_c,
                      __global const float *tcol, __global const float *scol,
                      const int nfx, const int nfy, const int npos,
                      __global float *d0, __global int *contact, __global ulong *work)
{
    const int p = FINE_X, q = FINE_Y, KP = COARSE_X, KQ = COARSE_Y, KS = SUPER_X, KT = SUPER_Y;
    const int run = RUN;
    const int g = get_global_id(0);
    const int ubeg = g * run;
    if (ubeg >= npos) return;
    const int uend = min(ubeg + run, npos), P = KP * p, PS = KS * P;
    float best[16];
    uint best_at[16], prev_at[16];
    int prev_n = 0, prev_u0 = 0;
    ulong cnt[COUNTERS] = {0};
    for (int u0 = ubeg; u0 < uend; u0 += 16) {
        const int nl = min(16, uend - u0);
        for (int v = 0; v < 16; ++v) {
            best[v] = v < nl ? prior[u0 + v] : -FLT_MAX;
            best_at[v] = 0;
        }
        // seed: the run's first group takes the best super anchor at u0 for the previous
        // group's contacts
        if (prev_n == 0) {
            for (int t = 0; t < nsx * nsy; ++t)
                cnt[PAIRS] += consider_point(track, nx, slider, Ls, u0, anchor_s[t].x,
                                             anchor_s[t].y, best, best_at);
            prev_n = 1;
            prev_u0 = u0;
            prev_at[0] = best_at[0];
        }
        for (int v = 0; v < nl; ++v) {
            const int u = u0 + v;
            for (int n = 0; n < prev_n; ++n) {
                const int j = prev_at[n] / Ls, i = prev_at[n] % Ls, un = prev_u0 + n;
                cnt[PAIRS] += consider_point(track, nx, slider, Ls, u, j, i, best + v,
                                             best_at + v)
                              + consider_point(track, nx, slider, Ls, u, j, i + un - u,
                                               best + v, best_at + v);
            }
        }
        // lanes past nl never pass: best = FLT_MAX, bounds -FLT_MAX
        for (int v = nl; v < 16; ++v) best[v] = FLT_MAX;
        float16 lb = LOAD16(best);
        for (int CS = 0; CS < nsy; ++CS) {
            __global const float *wrow = ws + (size_t)CS * nx + u0;
            __global const float *srow = smin_s + CS * nsx;
            const int C1 = min((CS + 1) * KT, ncy);
            for (int AS0 = 0; AS0 < nsx; AS0 += 32) {
                uint hits = 0;
                for (int k = 0; k < min(32, nsx - AS0); ++k)
                    hits |= (uint)any16(bound16(wrow + (AS0 + k) * PS, nl, srow[AS0 + k])
                                        >= lb) << k;
                for (; hits; hits &= hits - 1) {
                    const int AS = AS0 + 31 - clz(hits & -hits);
                    const int16 pass = bound16(wrow + AS * PS, nl, srow[AS]) >= lb;
                    if (!any16(pass)) continue;  // best has risen since
                    cnt[SUPER_VISITS] += lanes_set(pass);
                    for (int A = AS * KS; A < min((AS + 1) * KS, ncx); ++A) {
                        if (STRIPS && !any16(bound16(wst + (size_t)CS * nx + A * P + u0, nl,
                                                     smin_st[CS * ncx + A]) >= lb))
                            continue;
                        cnt[COARSE_BOUNDS] += (ulong)nl * (C1 - CS * KT);
                        for (int C = CS * KT; C < C1; ++C) {
                            if (!any16(bound16(wc + (size_t)C * nx + A * P + u0, nl,
                                               smin_c[C * ncx + A]) >= lb))
                                continue;
                            coarse_tile(track, nx, slider, Ls, ny, tcol_c, scol_c, tcol,
                                        scol, p, q, nfx, nfy, KP, KQ, A, C, u0, nl, best,
                                        best_at, &lb, cnt);
                        }
                    }
                }
            }
        }
        for (int v = 0; v < nl; ++v) {
            d0[u0 + v] = best[v] + 0.0f;
            contact[2 * (u0 + v)] = (int)(best_at[v] % (uint)Ls);
            contact[2 * (u0 + v) + 1] = (int)(best_at[v] / (uint)Ls);
            prev_at[v] = best_at[v];
        }
        prev_n = nl;
        prev_u0 = u0;
    }
    for (int k = 0; k < COUNTERS; ++k) work[COUNTERS * g + k] = cnt[k];
}
