// Tilting slider: the rest height at the load point of a slider free to translate along z
// and to tilt by small angles, for every position u (clrough/scan/tilt.py).
//
// With D(i, j) = track[j, i + u] - slider[j, i] (float32, the same pairs as the fixed scan),
// the slider's plane P(i, j) = h + a (i - px) + b (j - py) must stay above every D, and the
// load point (px, py) (slider index units) sinks as low as it can:
//     d_tilt(u) = min h  subject to  P(i, j) >= D(i, j) for every slider point.
// Its dual: max sum_k w_k D_k over convex weights w of slider points whose centroid is
// (px, py). A basis is a triangle of slider points containing the load point; its weights
// (barycentric coordinates of the load point) are dual feasible, so the plane through its
// three D values has h <= d_tilt, with equality iff no point lies above that plane.
//
// Per position: start from the best (highest h) of the corner triangle given by the host
// and warm starts from the triangles of earlier positions (D moves little from u to u + 1),
// then repeat: find the point most above the plane (violation > tol, a branch and bound over
// the pruned scan's tile tables), let it enter the triangle (the dual simplex ratio test:
// the vertex whose weight reaches zero first leaves), until no point is above the plane by
// more than tol. Each pivot raises h by (entering weight) x (violation), so it ends.
// A work-item walks its run of positions in groups of 16 lanes, as bb_scan does: the lanes
// search together (one float16 load bounds a tile at 16 positions), each with its own plane.
//
// Why the search finds every violation > tol. For a tile T at position u, the pruned scan's
// float32 bound B_T >= D(i, j) for every pair of T (kernels/bounds.cl), and the plane's
// minimum over T's rectangle is at a corner, so B_T - min_T P >= D - P on T; the fine-tile
// bound subtracts the plane column by column (its minimum over the tile's rows). The plane and
// violations are float64 (rounding ~1e-16 of the heights, far below tol); the float16 lane
// tests compare against the threshold lowered by a margin (1e-5 of the plane's and heights'
// magnitude) that covers their float32 rounding, so they only ever explore more. Slider coordinates
// are small integers and the load point a multiple of 1/2, so the barycentric numerators are
// exact in float64: a zero weight (the load point on an edge) is exactly zero.
//
// Build options: FINE_X, FINE_Y, COARSE_X, COARSE_Y, SUPER_X, SUPER_Y, STRIPS (as for
// bounds.cl), RUN (positions per work-item, a multiple of 16), POOL (candidates a search
// keeps per position), MAX_PIVOTS (per pool), MAX_ROUNDS (searches per position; a position
// that needs more is counted and reported by the host).

#pragma OPENCL EXTENSION cl_khr_fp64 : enable

#include "vec16.h"

#define MARGIN_REL 1e-5

typedef struct {
    int at[3];     // slider points j * Ls + i
    double w[3];   // their weights: the load point's barycentric coordinates
    double h, a, b;
} basis_t;

inline double pair_value(__global const float *track, int nx, __global const float *slider,
                         int Ls, int u, int at)
{
    const int j = at / Ls, i = at % Ls;
    return (double)(track[(size_t)j * nx + i + u] - slider[(size_t)j * Ls + i]);
}

// Twice the signed area of (x0, y0), (x1, y1), (x2, y2): exact for slider coordinates.
inline double cross2(double x0, double y0, double x1, double y1, double x2, double y2)
{
    return (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
}

// Barycentric numerators of (qx, qy) in the triangle at[]; returns the denominator.
inline double barycentric(const int *at, int Ls, double qx, double qy, double *n)
{
    double x[3], y[3];
    for (int k = 0; k < 3; ++k) { x[k] = at[k] % Ls; y[k] = at[k] / Ls; }
    n[0] = cross2(qx, qy, x[1], y[1], x[2], y[2]);
    n[1] = cross2(x[0], y[0], qx, qy, x[2], y[2]);
    n[2] = cross2(x[0], y[0], x[1], y[1], qx, qy);
    return cross2(x[0], y[0], x[1], y[1], x[2], y[2]);
}

// The plane through the triangle's three (i, j, D) and the load point's weights.
inline void solve_basis(basis_t *B, const double *D, int Ls, double px, double py)
{
    double n[3];
    const double det = barycentric(B->at, Ls, px, py, n);
    for (int k = 0; k < 3; ++k) B->w[k] = n[k] / det;
    double x[3], y[3];
    for (int k = 0; k < 3; ++k) { x[k] = B->at[k] % Ls - px; y[k] = B->at[k] / Ls - py; }
    // P(x, y) = h + a x + b y through the three points (x, y relative to the load point)
    B->a = ((D[1] - D[0]) * (y[2] - y[0]) - (D[2] - D[0]) * (y[1] - y[0])) / det;
    B->b = ((D[2] - D[0]) * (x[1] - x[0]) - (D[1] - D[0]) * (x[2] - x[0])) / det;
    B->h = B->w[0] * D[0] + B->w[1] * D[1] + B->w[2] * D[2];
}

// Let slider point v enter the triangle: the ratio test picks the leaving vertex (the
// first of the smallest ratios), so the load point stays inside. Returns 0 if no vertex can
// leave (v on the far side of no edge: cannot happen when v is above the plane).
inline int pivot(basis_t *B, int v, int Ls, double px, double py)
{
    double n[3];
    const double det = barycentric(B->at, Ls, (double)(v % Ls), (double)(v / Ls), n);
    int leave = -1;
    double ratio = INFINITY;
    for (int k = 0; k < 3; ++k) {
        const double beta = n[k] / det;
        if (!(beta > 0)) continue;
        const double r = fmax(B->w[k], 0.0) / beta;
        if (r < ratio) { ratio = r; leave = k; }
    }
    if (leave < 0) return 0;
    B->at[leave] = v;
    return 1;
}

inline void evaluate(basis_t *B, __global const float *track, int nx,
                     __global const float *slider, int Ls, int u, double px, double py)
{
    double D[3];
    for (int k = 0; k < 3; ++k) D[k] = pair_value(track, nx, slider, Ls, u, B->at[k]);
    solve_basis(B, D, Ls, px, py);
}

// Candidate start W for *B: kept if it holds the load point, is not flat, and is higher.
inline void consider_start(basis_t *B, basis_t W, __global const float *track, int nx,
                           __global const float *slider, int Ls, int u, double px, double py)
{
    double n[3];
    const double det = barycentric(W.at, Ls, px, py, n);
    if (det == 0) return;
    for (int k = 0; k < 3; ++k)
        if (n[k] / det < 0) return;
    evaluate(&W, track, nx, slider, Ls, u, px, py);
    if (W.h > B->h) *B = W;
}

// Warm starts at u from the triangle of position u - s: each vertex either the same slider
// point, or the one s steps behind (it meets the same track point at u).
inline void warm_start(basis_t *B, const basis_t *prev, int s, __global const float *track,
                       int nx, __global const float *slider, int Ls, int u, double px,
                       double py)
{
    for (int shift = 0; shift < 8; ++shift) {
        basis_t W = *prev;
        int ok = 1;
        for (int k = 0; k < 3; ++k)
            if (shift >> k & 1) {
                ok &= W.at[k] % Ls >= s;
                W.at[k] -= s;
            }
        if (ok) consider_start(B, W, track, nx, slider, Ls, u, px, py);
    }
}

// Minimum over x in [x0, x1] of a x, per lane.
inline float16 lin_min16(float16 a, float x0, float x1)
{
    return MINV(a * x0, a * x1);
}

inline float16 lanes_of(const double *x)
{
    float tmp[16];
    for (int v = 0; v < 16; ++v) tmp[v] = (float)x[v];
    return LOAD16(tmp);
}

// A lane's candidates: the POOL points most above its plane found by a search.
typedef struct {
    int n, at[POOL];
    double excess[POOL];
} pool_t;

// The pool's entry threshold: its smallest excess when full, else tol.
inline double pool_floor(const pool_t *c, double tol)
{
    if (c->n < POOL) return tol;
    double m = c->excess[0];
    for (int k = 1; k < POOL; ++k) m = fmin(m, c->excess[k]);
    return m;
}

inline void pool_add(pool_t *c, int at, double excess)
{
    int k = c->n;
    if (k == POOL) {  // replace the smallest (the first of them)
        k = 0;
        for (int m = 1; m < POOL; ++m)
            if (c->excess[m] < c->excess[k]) k = m;
    } else {
        ++c->n;
    }
    c->at[k] = at;
    c->excess[k] = excess;
}

// Every pair of the fine tile [i0, i1) x [j0, j1) at position u: the one most above the
// plane, if by more than *top, enters the pool (one per tile, so that the pool spans several
// asperities), and *top follows the pool's threshold. Returns the pairs evaluated.
inline ulong exact_tile(__global const float *track, int nx, __global const float *slider,
                        int Ls, int u, int i0, int i1, int j0, int j1, const basis_t *B,
                        double px, double py, double tol, double *top, pool_t *pool)
{
    double best = *top;
    int at = -1;
    for (int j = j0; j < j1; ++j) {
        __global const float *t = track + (size_t)j * nx + u;
        __global const float *s = slider + (size_t)j * Ls;
        const double pj = B->h + B->b * (j - py);
        for (int i = i0; i < i1; ++i) {
            const double v = (double)(t[i] - s[i]) - (pj + B->a * (i - px));
            if (v > best) { best = v; at = j * Ls + i; }
        }
    }
    if (at >= 0) {
        pool_add(pool, at, best);
        *top = pool_floor(pool, tol);
    }
    return (ulong)(i1 - i0) * (j1 - j0);
}

// For the lanes with top[v] < INFINITY (the others are done): the POOL slider points most
// above the lane's plane by more than tol, into pool[v] (empty if none).
inline void most_violated16(__global const float *track, int nx,
                            __global const float *slider, int Ls, int ny, int u0, int nl,
                            const basis_t *B, double px, double py, const double *margin,
                            double tol, double *top, pool_t *pool, __global const float *ws,
                            __global const float *smin_s, int nsx, int nsy,
                            __global const float *wst, __global const float *smin_st,
                            __global const float *wc, __global const float *smin_c, int ncx,
                            int ncy, __global const float *tcol_c,
                            __global const float *scol_c, __global const float *tcol,
                            __global const float *scol, int nfx, int nfy, ulong *cnt)
{
    const int p = FINE_X, q = FINE_Y, KP = COARSE_X, KQ = COARSE_Y, KS = SUPER_X,
              KT = SUPER_Y, P = KP * p, Q = KQ * q, PS = KS * P, QS = KT * Q;
    double h[16], a[16], b[16], floor[16];
    for (int v = 0; v < 16; ++v) {
        h[v] = B[v].h; a[v] = B[v].a; b[v] = B[v].b;
        floor[v] = top[v] - margin[v];
        pool[v].n = 0;
    }
    const float16 h16 = lanes_of(h), a16 = lanes_of(a), b16 = lanes_of(b);
    float16 t16 = lanes_of(floor);
    const float fx = (float)px, fy = (float)py;
    for (int CS = 0; CS < nsy; ++CS) {
        const float ys0 = CS * QS - fy, ys1 = min(CS * QS + QS, ny) - 1 - fy;
        const float16 hs = h16 + lin_min16(b16, ys0, ys1);
        uint hits = 0;
        for (int AS = 0; AS < nsx; ++AS) {
            if (AS % 32 == 0) {  // the next 32 super tiles' tests, their loads overlapping
                hits = 0;
                for (int k = 0; k < min(32, nsx - AS); ++k) {
                    const float x0 = (AS + k) * PS - fx, x1 = min((AS + k) * PS + PS, Ls) - 1 - fx;
                    hits |= (uint)any16(bound16(ws + (size_t)CS * nx + (AS + k) * PS + u0, nl,
                                                smin_s[CS * nsx + AS + k])
                                        - (hs + lin_min16(a16, x0, x1)) > t16) << k;
                }
                cnt[1] += min(32, nsx - AS);
            }
            if (!(hits >> (AS % 32) & 1)) continue;
            const float xs0 = AS * PS - fx, xs1 = min(AS * PS + PS, Ls) - 1 - fx;
            if (!any16(bound16(ws + (size_t)CS * nx + AS * PS + u0, nl, smin_s[CS * nsx + AS])
                       - (hs + lin_min16(a16, xs0, xs1)) > t16))
                continue;  // the thresholds have risen since
            for (int A = AS * KS; A < min(AS * KS + KS, ncx); ++A) {
                const float xc0 = A * P - fx, xc1 = min(A * P + P, Ls) - 1 - fx;
                const float16 xmin = lin_min16(a16, xc0, xc1);
                if (STRIPS && !any16(bound16(wst + (size_t)CS * nx + A * P + u0, nl,
                                             smin_st[CS * ncx + A]) - (hs + xmin) > t16))
                    continue;
                for (int C = CS * KT; C < min(CS * KT + KT, ncy); ++C) {
                    const float yc0 = C * Q - fy, yc1 = min(C * Q + Q, ny) - 1 - fy;
                    ++cnt[2];
                    if (!any16(bound16(wc + (size_t)C * nx + A * P + u0, nl,
                                       smin_c[C * ncx + A])
                               - (h16 + xmin + lin_min16(b16, yc0, yc1)) > t16))
                        continue;
                    // the coarse tile's column bound before its fine tiles
                    const float16 hC = h16 + lin_min16(b16, yc0, yc1);
                    __global const float *tC = tcol_c + (size_t)C * nx + u0;
                    __global const float *sC = scol_c + (size_t)C * Ls;
                    float16 mC = (float16)(-INFINITY);
                    for (int i = A * P; i < min(A * P + P, Ls); ++i)
                        mC = MAXV(mC, bound16(tC + i, nl, sC[i]) - a16 * (i - fx));
                    if (!any16(mC - hC > t16)) continue;
                    for (int c = C * KQ; c < min(C * KQ + KQ, nfy); ++c) {
                        const int j0 = c * q, j1 = min(j0 + q, ny);
                        const float16 hc = h16 + lin_min16(b16, j0 - fy, j1 - 1 - fy);
                        __global const float *tc = tcol + (size_t)c * nx + u0;
                        __global const float *sc = scol + (size_t)c * Ls;
                        for (int f = A * KP; f < min(A * KP + KP, nfx); ++f) {
                            const int i0 = f * p, i1 = min(i0 + p, Ls);
                            float16 m = (float16)(-INFINITY);
                            for (int i = i0; i < i1; ++i)
                                m = MAXV(m, bound16(tc + i, nl, sc[i]) - a16 * (i - fx));
                            const int16 mask = m - hc > t16;
                            if (!any16(mask)) continue;
                            int pass[16];
                            *(intu16 *)pass = mask;
                            for (int v = 0; v < nl; ++v) {
                                if (!pass[v]) continue;
                                ++cnt[3];
                                cnt[0] += exact_tile(track, nx, slider, Ls, u0 + v, i0, i1, j0,
                                                     j1, &B[v], px, py, tol, &top[v],
                                                     &pool[v]);
                                floor[v] = top[v] - margin[v];
                            }
                            t16 = lanes_of(floor);
                        }
                    }
                }
            }
        }
    }
}

// The excess of slider point `at` over the plane of B at position u (-INFINITY if `at` is
// off the slider's columns).
inline double excess_of(const basis_t *B, __global const float *track, int nx,
                        __global const float *slider, int Ls, int u, int i, int j, double px,
                        double py)
{
    if (i < 0 || i >= Ls) return -INFINITY;
    return (double)(track[(size_t)j * nx + i + u] - slider[(size_t)j * Ls + i])
           - (B->h + B->a * (i - px) + B->b * (j - py));
}

// Pivots B at position u on candidate supports, the most above its plane first, while one
// is above by more than tol. Candidate m is the slider point at[m] found at position
// from[m], taken as the same slider point or as the one meeting the same track point at u.
// Returns the pivots made.
inline ulong local_solve(basis_t *B, int u, const int *at, const int *from, int n,
                         __global const float *track, int nx, __global const float *slider,
                         int Ls, double px, double py, double tol)
{
    ulong pivots = 0;
    for (; pivots < MAX_PIVOTS; ++pivots) {
        int best = -1;
        double top = tol;
        for (int m = 0; m < n; ++m) {
            const int i = at[m] % Ls, j = at[m] / Ls;
            for (int same_track = 0; same_track < 2; ++same_track) {
                const int ii = same_track ? i + from[m] - u : i;
                const double e = excess_of(B, track, nx, slider, Ls, u, ii, j, px, py);
                if (e > top) { top = e; best = j * Ls + ii; }
            }
        }
        if (best < 0 || !pivot(B, best, Ls, px, py)) break;
        evaluate(B, track, nx, slider, Ls, u, px, py);
    }
    return pivots;
}

// Work counters per work-item (cnt): exact pairs, super bounds, coarse bounds, fine tiles
// evaluated exactly (per lane), pivots, positions that reached MAX_ROUNDS.
__kernel void tilt_scan(__global const float *track, const int nx,
                        __global const float *slider, const int Ls, const int ny,
                        __global const float *ws, __global const float *smin_s,
                        const int nsx, const int nsy,
                        __global const float *wst, __global const float *smin_st,
                        __global const float *wc, __global const float *smin_c,
                        const int ncx, const int ncy,
                        __global const float *tcol_c, __global const float *scol_c,
                        __global const float *tcol, __global const float *scol,
                        const int nfx, const int nfy, const int npos,
                        const double px, const double py, const double tol,
                        const double scale,
                        const int c0, const int c1, const int c2,
                        __global const int *contact, __global double *plane, __global int *support,
                        __global double *weight, __global ulong *work)
{
    const int g = get_global_id(0), ubeg = g * RUN;
    if (ubeg >= npos) return;
    const int uend = min(ubeg + RUN, npos);
    const double ex = fmax(px, Ls - 1 - px), ey = fmax(py, ny - 1 - py);
    ulong cnt[6] = {0};
    basis_t B[16], prev[16];
    double top[16], margin[16];
    pool_t pool[16];
    int cand_at[16 * (3 + POOL)], cand_from[16 * (3 + POOL)];
    for (int u0 = ubeg; u0 < uend; u0 += 16) {
        const int nl = min(16, uend - u0);
        // candidates before any search: the group's fixed contacts and the previous group's
        // supports
        int ncand = 0;
        for (int w = 0; w < nl; ++w) {
            cand_at[ncand] = contact[2 * (u0 + w) + 1] * Ls + contact[2 * (u0 + w)];
            cand_from[ncand++] = u0 + w;
        }
        for (int w = 0; w < 16 * 3 && u0 > ubeg; ++w) {
            cand_at[ncand] = prev[w / 3].at[w % 3];
            cand_from[ncand++] = u0 - 16 + w / 3;
        }
        for (int v = 0; v < 16; ++v) {
            const int u = u0 + min(v, nl - 1);
            basis_t corner = {{c0, c1, c2}};
            evaluate(&corner, track, nx, slider, Ls, u, px, py);
            B[v] = corner;
            if (u0 > ubeg) {
                warm_start(&B[v], &prev[15], v + 1, track, nx, slider, Ls, u, px, py);
                warm_start(&B[v], &prev[v], 16, track, nx, slider, Ls, u, px, py);
            }
            if (v < nl)
                cnt[4] += local_solve(&B[v], u, cand_at, cand_from, ncand, track, nx, slider,
                                      Ls, px, py, tol);
            top[v] = v < nl ? tol : INFINITY;
        }
        // rounds: a search fills each lane's pool; each searching lane then pivots on the
        // points of every lane's pool until none is above its plane; done when a search
        // finds no point above any plane
        for (int n = 0;; ++n) {
            for (int v = 0; v < 16; ++v)
                margin[v] = MARGIN_REL * (fabs(B[v].h) + fabs(B[v].a) * ex
                                          + fabs(B[v].b) * ey + scale);
            most_violated16(track, nx, slider, Ls, ny, u0, nl, B, px, py, margin, tol, top,
                            pool, ws, smin_s, nsx, nsy, wst, smin_st, wc, smin_c, ncx, ncy,
                            tcol_c, scol_c, tcol, scol, nfx, nfy, cnt);
            ncand = 0;
            for (int v = 0; v < nl; ++v) {
                if (top[v] == INFINITY) continue;
                for (int m = 0; m < pool[v].n; ++m) {
                    cand_at[ncand] = pool[v].at[m];
                    cand_from[ncand++] = u0 + v;
                }
            }
            int moved = 0;
            for (int v = 0; v < nl; ++v) {
                if (top[v] == INFINITY) continue;
                top[v] = INFINITY;  // done unless it pivots below
                if (!pool[v].n) continue;
                if (n == MAX_ROUNDS) { ++cnt[5]; continue; }
                cnt[4] += local_solve(&B[v], u0 + v, cand_at, cand_from, ncand, track, nx,
                                      slider, Ls, px, py, tol);
                top[v] = tol;
                moved = 1;
            }
            if (!moved) break;
            // a lane still searching takes its left neighbour's triangle if that is higher
            for (int v = 1; v < nl; ++v)
                if (top[v] != INFINITY)
                    warm_start(&B[v], &B[v - 1], 1, track, nx, slider, Ls, u0 + v, px, py);
        }
        for (int v = 0; v < nl; ++v) {
            const int u = u0 + v;
            plane[3 * u] = B[v].h;
            plane[3 * u + 1] = B[v].a;
            plane[3 * u + 2] = B[v].b;
            for (int k = 0; k < 3; ++k) {
                support[3 * u + k] = B[v].at[k];
                weight[3 * u + k] = B[v].w[k];
            }
        }
        for (int v = 0; v < 16; ++v) prev[v] = B[min(v, nl - 1)];
    }
    for (int k = 0; k < 6; ++k) work[6 * g + k] = cnt[k];
}
