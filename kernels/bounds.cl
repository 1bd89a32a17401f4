// Pruned exact scan: the same d0[u] = max over (j, i) of track[j, i + u] - slider[j, i] and
// the same contact point as scan_brute (kernels/scan.cl), evaluating exactly only the slider
// tiles that can hold the maximum.
//
// Tiles. The slider is cut into fine tiles of p x q points (columns x rows) and coarse tiles
// of KP x KQ fine tiles; edge tiles are smaller when Ls is not a multiple. Fine row block c
// is rows [c q, min(c q + q, Ls)), coarse row block C rows [C KQ q, ...).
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
//   fine tile:   max over the tile's columns i of (track column maximum over the fine row
//                block at i + u) - (slider column minimum over that block at i): p loads,
//                tighter than one rectangle, and only paid for coarse survivors.
// Lower bound. Each tile's anchor, the point of its slider minimum, gives one exact pair at
// every u; the maximum of exact pairs is <= d0[u]. A tile survives when its bound >= the
// lower bound (ties kept), so every pair equal to d0[u] lies in a surviving fine tile, and
// the exact maximum over survivors is d0[u] and its smallest (j, i) is the contact.
//
// Reductions across work-items use 32-bit atomics only (core OpenCL 1.1): atomic_max on an
// order-preserving uint image of the float (key_of), then atomic_min on j * Ls + i among the
// tiles whose exact maximum equals d0. Orders of work-items do not matter: max and min are
// exact and the tie rule is a total order.

// Order-preserving uint image of a finite float; -0 is mapped to +0 first (they compare
// equal, and brute and reference return +0). Key 0 lies below every finite float.
inline uint key_of(float v)
{
    const uint b = as_uint(v + 0.0f);
    return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}

inline float value_of(uint k)
{
    return as_float((k & 0x80000000u) ? (k & 0x7FFFFFFFu) : ~k);
}

// --- per draw: tiles of the slider, column extremes of both surfaces ----------------------

// Fine tile (a, c): minimum of the slider and its anchor (j, i), the first point holding it.
__kernel void slider_fine_tiles(__global const float *slider, const int Ls, const int p,
                                const int q, const int nfx, const int nfy,
                                __global float *smin, __global int2 *anchor)
{
    const int a = get_global_id(0), c = get_global_id(1);
    if (a >= nfx || c >= nfy) return;
    const int i0 = a * p, i1 = min(i0 + p, Ls), j0 = c * q, j1 = min(j0 + q, Ls);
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

// out[c, x] = max (sign = 1) or min (sign = -1) of z[j, x] over rows j of block c.
__kernel void column_extreme(__global const float *z, const int nx, const int ny,
                             const int rows, const int sign, __global float *out)
{
    const int x = get_global_id(0), c = get_global_id(1);
    if (x >= nx || c * rows >= ny) return;
    const int j1 = min(c * rows + rows, ny);
    float m = z[(size_t)c * rows * nx + x];
    for (int j = c * rows + 1; j < j1; ++j) {
        const float v = z[(size_t)j * nx + x];
        m = sign > 0 ? max(m, v) : min(m, v);
    }
    out[(size_t)c * nx + x] = m;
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
        m = max(m, row[v]);
        dst[v] = m;
    }
    float pre = -FLT_MAX;
    for (int v = v0 + 1; v < v1; ++v) {
        const int x = v + w - 1;  // runs through segment k + 1 in order
        if (x < n) pre = max(pre, row[x]);
        dst[v] = max(dst[v], pre);
    }
}

// --- per batch of positions u0 .. u0 + nb - 1 (index ul = u - u0) -------------------------

// Coarse level, one work-item per position: lower bound from the coarse anchors, then append
// every coarse tile whose bound reaches it to s1 as (ul, tile). Also resets the batch's keys.
__kernel void coarse_pass(__global const float *track, const int nx,
                          __global const float *wc, __global const float *smin_c,
                          __global const int2 *anchor_c, const int ncx, const int ncy,
                          const int P, const int u0, const int nb,
                          __global uint *lbkey, __global uint *d0key, __global uint *ckey,
                          __global uint2 *s1, volatile __global uint *s1_count, const uint cap)
{
    const int ul = get_global_id(0);
    if (ul >= nb) return;
    const int u = u0 + ul, ntiles = ncx * ncy;
    float lb = -FLT_MAX;
    for (int t = 0; t < ntiles; ++t) {
        const int2 at = anchor_c[t];
        lb = max(lb, track[(size_t)at.x * nx + at.y + u] - smin_c[t]);
    }
    lbkey[ul] = key_of(lb);
    d0key[ul] = 0u;
    ckey[ul] = 0xFFFFFFFFu;
    for (int C = 0; C < ncy; ++C) {
        __global const float *w = wc + (size_t)C * nx + u;
        for (int A = 0; A < ncx; ++A)
            if (w[A * P] - smin_c[C * ncx + A] >= lb) {
                const uint k = atomic_inc(s1_count);
                if (k < cap) s1[k] = (uint2)(ul, C * ncx + A);
            }
    }
}

// Fine tile number sub (0 .. KP KQ - 1) of coarse survivor k, as a fine tile index, or -1.
inline int fine_of(uint2 item, int sub, int ncx, int KP, int KQ, int nfx, int nfy)
{
    const int A = item.y % ncx, C = item.y / ncx;
    const int a = A * KP + sub % KP, c = C * KQ + sub / KP;
    return (a < nfx && c < nfy) ? c * nfx + a : -1;
}

// Fine anchors of the coarse survivors raise the lower bound (exact pairs).
__kernel void fine_lower(__global const float *track, const int nx,
                         __global const float *smin_f, __global const int2 *anchor_f,
                         const int nfx, const int nfy, const int ncx, const int KP,
                         const int KQ, const int u0,
                         __global const uint2 *s1, const uint n1, __global uint *lbkey)
{
    const int sub = get_global_id(0);
    const uint k = get_global_id(1);
    if (k >= n1 || sub >= KP * KQ) return;
    const uint2 item = s1[k];
    const int f = fine_of(item, sub, ncx, KP, KQ, nfx, nfy);
    if (f < 0) return;
    const int2 at = anchor_f[f];
    const float v = track[(size_t)at.x * nx + at.y + u0 + item.x] - smin_f[f];
    atomic_max(lbkey + item.x, key_of(v));
}

// Fine bounds of the coarse survivors' fine tiles; append survivors to s2 as (ul, fine tile).
__kernel void fine_filter(__global const float *tmax_f, const int nx,
                          __global const float *smin_cols, const int Ls, const int p,
                          const int nfx, const int nfy, const int ncx, const int KP,
                          const int KQ, const int u0,
                          __global const uint2 *s1, const uint n1, __global const uint *lbkey,
                          __global uint2 *s2, volatile __global uint *s2_count, const uint cap)
{
    const int sub = get_global_id(0);
    const uint k = get_global_id(1);
    if (k >= n1 || sub >= KP * KQ) return;
    const uint2 item = s1[k];
    const int f = fine_of(item, sub, ncx, KP, KQ, nfx, nfy);
    if (f < 0) return;
    const int a = f % nfx, c = f / nfx, i0 = a * p, i1 = min(i0 + p, Ls);
    __global const float *t = tmax_f + (size_t)c * nx + u0 + item.x;
    __global const float *s = smin_cols + (size_t)c * Ls;
    float bound = -FLT_MAX;
    for (int i = i0; i < i1; ++i)
        bound = max(bound, t[i] - s[i]);
    if (bound >= value_of(lbkey[item.x])) {
        const uint n = atomic_inc(s2_count);
        if (n < cap) s2[n] = (uint2)(item.x, f);
    }
}

// Exact maximum of each surviving fine tile and its first (j, i) in (j, i) order;
// d0key[ul] = max over the tiles. pairs counts the pairs evaluated.
__kernel void exact_tiles(__global const float *track, const int nx,
                          __global const float *slider, const int Ls, const int p,
                          const int q, const int nfx, const int u0,
                          __global const uint2 *s2, const uint n2,
                          __global float *tile_max, __global uint *tile_at,
                          __global uint *d0key, volatile __global uint *pairs)
{
    const uint k = get_global_id(0);
    if (k >= n2) return;
    const uint2 item = s2[k];
    const int a = item.y % nfx, c = item.y / nfx, u = u0 + item.x;
    const int i0 = a * p, i1 = min(i0 + p, Ls), j0 = c * q, j1 = min(j0 + q, Ls);
    float best = -FLT_MAX;
    uint at = 0u;
    for (int j = j0; j < j1; ++j) {
        __global const float *t = track + (size_t)j * nx + u;
        __global const float *s = slider + (size_t)j * Ls;
        for (int i = i0; i < i1; ++i) {
            const float v = t[i] - s[i];
            if (v > best) { best = v; at = (uint)j * Ls + i; }
        }
    }
    tile_max[k] = best;
    tile_at[k] = at;
    atomic_max(d0key + item.x, key_of(best));
    atomic_add(pairs, (uint)((i1 - i0) * (j1 - j0)));
}

// Contact: the smallest j * Ls + i among tiles whose maximum equals d0.
__kernel void contact_tiles(__global const uint2 *s2, const uint n2,
                            __global const float *tile_max, __global const uint *tile_at,
                            __global const uint *d0key, __global uint *ckey)
{
    const uint k = get_global_id(0);
    if (k >= n2) return;
    const uint ul = s2[k].x;
    if (tile_max[k] == value_of(d0key[ul]))
        atomic_min(ckey + ul, tile_at[k]);
}

// d0 and contact (i, j) of the batch's positions.
__kernel void finish(__global const uint *d0key, __global const uint *ckey, const int Ls,
                     const int u0, const int nb, __global float *d0, __global int *contact)
{
    const int ul = get_global_id(0);
    if (ul >= nb) return;
    const uint c = ckey[ul];
    d0[u0 + ul] = value_of(d0key[ul]);
    contact[2 * (u0 + ul)] = (int)(c % (uint)Ls);
    contact[2 * (u0 + ul) + 1] = (int)(c / (uint)Ls);
}
