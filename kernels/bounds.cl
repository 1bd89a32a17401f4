// Pruned exact scan: the same d0[u] = max over (j, i) of track[j, i + u] - slider[j, i] and
// the same contact point as scan_brute (kernels/scan.cl), evaluating exactly only the slider
// tiles that can hold the maximum.
//
// Tiles. The slider (ny rows of Ls points: the whole slider, or a slab of its rows) is cut
// into fine tiles of p x q points (columns x rows) and coarse tiles of KP x KQ fine tiles;
// edge tiles are smaller when Ls or ny is not a multiple. Fine row block c is rows
// [c q, min(c q + q, ny)), coarse row block C rows [C KQ q, ...).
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
// FMA contraction to fuse with. max/min are exact. Heights are finite with |z| <= 1e38
// (checked by the host), so no difference overflows or is NaN.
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

// Vector helpers. The pocl-binary-distribution build calls vload16, vstore16, any, max and
// isgreaterequal out of line (a function call per use in the hot loops); these are plain
// language operations that the compiler inlines. LOAD16/STORE16: 16 floats at any 4-byte
// aligned address (an unaligned vector load on x86). MAXV is max for non-NaN operands
// (there are none here). ANY16: any lane of a comparison result set.
typedef float floatu16 __attribute__((ext_vector_type(16), aligned(4)));
typedef int intu16 __attribute__((ext_vector_type(16), aligned(4)));
#define LOAD16(p) (*(const floatu16 *)(p))
#define GLOAD16(p) (*(__global const floatu16 *)(p))
#define STORE16(v, p) (*(floatu16 *)(p) = (v))
#define GSTORE16(v, p) (*(__global floatu16 *)(p) = (v))
#define MAXV(a, b) ((a) > (b) ? (a) : (b))
#define MINV(a, b) ((a) < (b) ? (a) : (b))
inline int any16(int16 m)
{
    const int8 a = m.lo | m.hi;
    const int4 b = a.lo | a.hi;
    const int2 c = b.lo | b.hi;
    return (c.x | c.y) != 0;
}

// --- per draw: tiles of the slider, column extremes of both surfaces ----------------------

// Fine tile (a, c): minimum of the slider and its anchor (j, i), the first point holding it.
__kernel void slider_fine_tiles(__global const float *slider, const int Ls, const int ny,
                                const int p, const int q, const int nfx, const int nfy,
                                __global float *smin, __global int2 *anchor)
{
    const int a = get_global_id(0), c = get_global_id(1);
    if (a >= nfx || c >= nfy) return;
    const int i0 = a * p, i1 = min(i0 + p, Ls), j0 = c * q, j1 = min(j0 + q, ny);
    float m = slider[(size_t)j0 * Ls + i0];
    int2 at = (int2)(j0, i0);
    for (int j = j0; j < j1; ++j)
        for (int i = i0; i < i1; ++i) {
            const float s = slider[(size_t)j * Ls + i];
            if (s < m) { m = s; at = (int2)(j, i); }
        }
    smin[c * nfx + a] = m;
    anchor[c * nfx + a] = at;
}

// Coarse tile (A, C): minimum and anchor over its fine tiles.
__kernel void slider_coarse_tiles(__global const float *smin_f, __global const int2 *anchor_f,
                                  const int nfx, const int nfy, const int KP, const int KQ,
                                  const int ncx, const int ncy,
                                  __global float *smin_c, __global int2 *anchor_c)
{
    const int A = get_global_id(0), C = get_global_id(1);
    if (A >= ncx || C >= ncy) return;
    const int a0 = A * KP, a1 = min(a0 + KP, nfx), c0 = C * KQ, c1 = min(c0 + KQ, nfy);
    float m = smin_f[c0 * nfx + a0];
    int2 at = anchor_f[c0 * nfx + a0];
    for (int c = c0; c < c1; ++c)
        for (int a = a0; a < a1; ++a)
            if (smin_f[c * nfx + a] < m) { m = smin_f[c * nfx + a]; at = anchor_f[c * nfx + a]; }
    smin_c[C * ncx + A] = m;
    anchor_c[C * ncx + A] = at;
}

// out[c, x] = max (column_max) or min (column_min) of z[j, x] over rows j of block c
// (rows c rows .. c rows + rows - 1, clipped at ny). A work-item does VW = 16 columns as one
// float16 (one AVX-512 register; the scalar tail handles nx not a multiple of 16).
#define COLUMN_EXTREME(NAME, OP)                                                            \
__kernel void NAME(__global const float *z, const int nx, const int ny, const int rows,     \
                   __global float *out)                                                   \
{                                                                                         \
    const int x0 = get_global_id(0) * 16, c = get_global_id(1);                           \
    if (x0 >= nx || c * rows >= ny) return;                                               \
    const int j0 = c * rows, j1 = min(j0 + rows, ny);                                     \
    if (x0 + 16 <= nx) {                                                                  \
        float16 m = GLOAD16(z + (size_t)j0 * nx + x0);                                    \
        for (int j = j0 + 1; j < j1; ++j)                                                 \
            m = OP(m, GLOAD16(z + (size_t)j * nx + x0));                                  \
        GSTORE16(m, out + (size_t)c * nx + x0);                                           \
    } else {                                                                              \
        for (int x = x0; x < nx; ++x) {                                                   \
            float m = z[(size_t)j0 * nx + x];                                             \
            for (int j = j0 + 1; j < j1; ++j)                                             \
                m = OP(m, z[(size_t)j * nx + x]);                                         \
            out[(size_t)c * nx + x] = m;                                                  \
        }                                                                                 \
    }                                                                                     \
}
COLUMN_EXTREME(column_max, MAXV)
COLUMN_EXTREME(column_min, MINV)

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
// float16 of positions: the coarse bounds of 16 consecutive u are one contiguous load).
// Per position it keeps the best exact pair found so far, (best, at = j * Ls + i); a pair
// replaces it if greater, or equal with a smaller at, so the final (best, at) is d0 and the
// contact whatever the order of visits. best is always an exact pair, hence <= d0, and a
// tile is visited when its bound >= best (ties kept): every pair equal to d0 is visited.
// Slabs: best starts from prior[u], the maximum of the slabs of smaller rows (-FLT_MAX for
// the first), with at = 0 so that a pair equal to it does not replace it (the earlier slab's
// contact has the smaller j). The result beats the prior only if d0[u] > prior[u]; the host
// keeps the prior otherwise. No real pair is -FLT_MAX (|z| <= 1e38).
//   seed:   the group's best starts from exact pairs: at the previous group's contacts (the
//           same slider point, and the same track point, at u: d0 is smooth in u on
//           correlated surfaces, so this is already close to d0), or, for the run's first
//           group, at every coarse anchor (the tile's slider minimum);
//   coarse: one bound per (position, coarse tile), 16 positions at a time; lanes whose
//           bound reaches their best descend (rare, per lane);
//   fine:   bounds of the coarse tile's fine tiles, then the exact pairs of fine tiles whose
//           bound reaches best.
// No atomics, no lists: each position's result is computed by one work-item, so it is
// deterministic. Work counters per work-item: exact pairs, coarse and fine tiles visited.

inline void consider(float v, uint at, float *best, uint *best_at)
{
    if (v > *best || (v == *best && at < *best_at)) {
        *best = v;
        *best_at = at;
    }
}

// The pair of slider point (j, i) at position u, if i is a slider column.
inline void consider_point(__global const float *track, int nx, __global const float *slider,
                           int Ls, int u, int j, int i, float *best, uint *best_at)
{
    if (i >= 0 && i < Ls)
        consider(track[(size_t)j * nx + i + u] - slider[(size_t)j * Ls + i],
                 (uint)j * Ls + i, best, best_at);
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

__kernel void bb_scan(__global const float *track, const int nx,
                      __global const float *slider, const int Ls, const int ny,
                      __global const float *prior,
                      __global const float *ws, __global const float *smin_s,
                      __global const int2 *anchor_s, const int nsx, const int nsy,
                      const int KS, const int KT,
                      __global const float *wst, __global const float *smin_st,
                      __global const float *wc, __global const float *smin_c,
                      const int ncx, const int ncy,
                      __global const float *tcol_c, __global const float *scol_c,
                      __global const float *tcol, __global const float *scol,
                      const int p, const int q, const int nfx, const int nfy,
                      const int KP, const int KQ, const int npos, const int run,
                      __global float *d0, __global int *contact, __global ulong *work)
{
    const int g = get_global_id(0);
    const int ubeg = g * run;
    if (ubeg >= npos) return;
    const int uend = min(ubeg + run, npos), P = KP * p, PS = KS * P;
    float best[16];
    uint best_at[16], prev_at[16];
    int prev_n = 0, prev_u0 = 0;
    ulong pairs = 0, coarse_visits = 0, fine_visits = 0, super_visits = 0, coarse_bounds = 0;
    for (int u0 = ubeg; u0 < uend; u0 += 16) {
        const int nl = min(16, uend - u0);
        for (int v = 0; v < 16; ++v) {
            best[v] = v < nl ? prior[u0 + v] : -FLT_MAX;
            best_at[v] = 0;
        }
        // seed
        for (int v = 0; v < nl; ++v) {
            const int u = u0 + v;
            if (prev_n == 0) {
                for (int t = 0; t < nsx * nsy; ++t)
                    consider_point(track, nx, slider, Ls, u, anchor_s[t].x, anchor_s[t].y,
                                   best + v, best_at + v);
            }
            for (int n = 0; n < prev_n; ++n) {
                const int j = prev_at[n] / Ls, i = prev_at[n] % Ls, un = prev_u0 + n;
                consider_point(track, nx, slider, Ls, u, j, i, best + v, best_at + v);
                consider_point(track, nx, slider, Ls, u, j, i + un - u, best + v, best_at + v);
            }
        }
        // super tiles, then their coarse tiles, 16 positions at a time (lanes past nl never
        // pass: best = FLT_MAX, bounds -FLT_MAX)
        for (int v = nl; v < 16; ++v) best[v] = FLT_MAX;
        float16 lb = LOAD16(best);
        for (int CS = 0; CS < nsy; ++CS) {
            const int C0 = CS * KT, C1 = min(C0 + KT, ncy);
            for (int AS = 0; AS < nsx; ++AS) {
                __global const float *w = ws + (size_t)CS * nx + AS * PS + u0;
                float16 b;
                if (nl == 16) {
                    b = GLOAD16(w);
                } else {
                    float tmp[16];
                    for (int v = 0; v < 16; ++v) tmp[v] = v < nl ? w[v] : -FLT_MAX;
                    b = LOAD16(tmp);
                }
                b -= (float16)(smin_s[CS * nsx + AS]);
                const int16 pass = b >= lb;
                if (!any16(pass)) continue;
#if BB_STOP == 1
                continue;
#endif
                int lanes[16];
                *(intu16 *)lanes = pass;
                for (int v = 0; v < nl; ++v) super_visits += lanes[v] != 0;
                const int A0 = AS * KS, A1 = min(A0 + KS, ncx);
                for (int A = A0; A < A1; ++A) {
                    // strip: the super row block x coarse column A (contains its coarse tiles)
#ifndef STRIPS
#define STRIPS 1
#endif
                    if (STRIPS && nl == 16) {
                        const float16 bst = GLOAD16(wst + (size_t)CS * nx + A * P + u0)
                                            - (float16)(smin_st[CS * ncx + A]);
                        if (!any16(bst >= lb)) continue;
                    }
                    coarse_bounds += (ulong)nl * (C1 - C0);
                for (int C = C0; C < C1; ++C) {
                    const int c0 = C * KQ, c1 = min(c0 + KQ, nfy);
                        __global const float *wq = wc + (size_t)C * nx + A * P + u0;
                        float16 bc;
                        if (nl == 16) {
                            bc = GLOAD16(wq);
                        } else {  // the last group: do not read past the last position
                            float tmp[16];
                            for (int v = 0; v < 16; ++v) tmp[v] = v < nl ? wq[v] : -FLT_MAX;
                            bc = LOAD16(tmp);
                        }
                        bc -= (float16)(smin_c[C * ncx + A]);
                        if (!any16(bc >= lb)) continue;
#if BB_STOP == 2
                        continue;
#endif
                        float bs[16];
                        STORE16(bc, bs);
                        const int a0 = A * KP, a1 = min(a0 + KP, nfx);
                        if (nl == 16) {
                            // column bound of the coarse tile: track column maxima minus
                            // slider column minima over the coarse row block
                            {
                                __global const float *tc = tcol_c + (size_t)C * nx + u0;
                                __global const float *sc = scol_c + (size_t)C * Ls;
                                const int i1 = min((A + 1) * P, Ls);
                                float16 cb = (float16)(-FLT_MAX);
                                for (int i = A * P; i < i1; ++i)
                                    cb = MAXV(cb, GLOAD16(tc + i) - (float16)(sc[i]));
                                const int16 m = cb >= lb;
                                if (!any16(m)) continue;
                                int lanes[16];
                                *(intu16 *)lanes = m;
                                for (int v = 0; v < 16; ++v) coarse_visits += lanes[v] != 0;
                            }
                            // fine bounds of all 16 lanes at once: column i of the tile at
                            // positions u0 .. u0 + 15 is one contiguous load of tcol
                            for (int c = c0; c < c1; ++c) {
                                __global const float *tc = tcol + (size_t)c * nx + u0;
                                __global const float *sc = scol + (size_t)c * Ls;
                                for (int a = a0; a < a1; ++a) {
                                    const int i0 = a * p, i1 = min(i0 + p, Ls);
                                    float16 fb = (float16)(-FLT_MAX);
                                    for (int i = i0; i < i1; ++i)
                                        fb = MAXV(fb, GLOAD16(tc + i) - (float16)(sc[i]));
                                    if (!any16(fb >= lb)) continue;
#if BB_STOP == 3
                                    continue;
#endif
                                    float fs[16];
                                    STORE16(fb, fs);
                                    for (int v = 0; v < 16; ++v) {
                                        if (!(fs[v] >= best[v])) continue;
                                        ++fine_visits;
                                        pairs += exact_tile(track, nx, slider, Ls, ny, u0 + v,
                                                            c * q, a * p, p, q, best + v,
                                                            best_at + v);
                                    }
                                    lb = LOAD16(best);
                                }
                            }
                        } else {  // the last group of the scan: lane by lane
                            for (int v = 0; v < nl; ++v) {
                                if (!(bs[v] >= best[v])) continue;
                                ++coarse_visits;
                                const int u = u0 + v;
                                for (int c = c0; c < c1; ++c) {
                                    __global const float *tc = tcol + (size_t)c * nx + u;
                                    __global const float *sc = scol + (size_t)c * Ls;
                                    for (int a = a0; a < a1; ++a) {
                                        const int i0 = a * p, i1 = min(i0 + p, Ls);
                                        float fb = -FLT_MAX;
                                        for (int i = i0; i < i1; ++i)
                                            fb = MAXV(fb, tc[i] - sc[i]);
                                        if (!(fb >= best[v])) continue;
                                        ++fine_visits;
                                        pairs += exact_tile(track, nx, slider, Ls, ny, u,
                                                            c * q, a * p, p, q, best + v,
                                                            best_at + v);
                                    }
                                }
                            }
                        }
                        lb = LOAD16(best);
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
    work[5 * g] = pairs;
    work[5 * g + 1] = coarse_visits;
    work[5 * g + 2] = fine_visits;
    work[5 * g + 3] = super_visits;
    work[5 * g + 4] = coarse_bounds;
}
