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
// pivot on likely supports (the fixed contacts, the previous supports, their neighbours),
// then search: a branch and bound over the pruned scan's tile tables for points above the
// plane by more than tol. Each one found enters the triangle at once (the dual simplex ratio
// test: the vertex whose weight reaches zero first leaves), and the search goes on against
// the higher plane. Each pivot raises h by (entering weight) x (violation), so it ends.
// A work-item walks its run of positions in groups of 16 lanes, as bb_scan does: the lanes
// search together (one float16 load bounds a tile at 16 positions), each with its own plane.
// The search sweeps the super tiles cyclically, always in the same order; a lane is done
// when the last whole sweep's worth of super tiles were searched without a pivot (solve16).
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
// Build options: the tiles' (kernels/tables.h), RUN (positions per work-item, a multiple of
// 16), MAX_PIVOTS (per local solve on candidate supports), MAX_SWEEPS (sweeps over the super
// tiles per group; a position that needs more is counted and reported by the host), and the
// work counters: WORK_<NAME> indexes the counter NAME of clrough/scan/tilt.py's
// WORK_COUNTERS, WORK_COUNTERS their number.

#pragma OPENCL EXTENSION cl_khr_fp64 : enable

#include "tables.h"

#define MARGIN_REL 1e-5
#define HOT 32    // super tiles searched first, those of the starting planes' largest slack
#define CLIMB 1   // the neighbourhood of a vertex that a support may drift to, grid steps

// The searches wait on cache misses: the tile tables and the pairs are spread over tens of
// MB. They ask for a batch of lines first so that the misses overlap (a hint only).
#ifdef __x86_64__
#define PREFETCH(p) __builtin_prefetch(p)
#else
#define PREFETCH(p)
#endif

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

// The slack the float16 lane tests allow for their float32 rounding: 1e-5 of the plane's
// and heights' magnitudes (ex, ey: the load point's largest distances to the slider's edges).
inline double margin_of(const basis_t *B, double ex, double ey, double scale)
{
    return MARGIN_REL * (fabs(B->h) + fabs(B->a) * ex + fabs(B->b) * ey + scale);
}

// The pair of the fine tile [i0, i1) x [j0, j1) at position u most above B's plane, if by
// more than tol: its slider point j * Ls + i, else -1. *pairs counts the pairs evaluated.
inline int most_violated_in_tile(__global const float *track, int nx,
                                 __global const float *slider, int Ls, int u, int i0, int i1,
                                 int j0, int j1, const basis_t *B, double px, double py,
                                 double tol, ulong *pairs)
{
    double best = tol;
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
    *pairs += (ulong)(i1 - i0) * (j1 - j0);
    return at;
}

// The lanes' planes and thresholds as float16: the tile tests' view of B.
typedef struct {
    float16 h, a, b, t;
} lanes16_t;

inline lanes16_t lanes_of_bases(const basis_t *B, const double *floor)
{
    double h[16], a[16], b[16];
    for (int v = 0; v < 16; ++v) { h[v] = B[v].h; a[v] = B[v].a; b[v] = B[v].b; }
    return (lanes16_t){lanes_of(h), lanes_of(a), lanes_of(b), lanes_of(floor)};
}

// Per lane, the plane's minimum over the rectangle [x0, x1] x [y0, y1] (relative to the
// load point).
inline float16 plane_min16(const lanes16_t *P, float x0, float x1, float y0, float y1)
{
    return P->h + lin_min16(P->a, x0, x1) + lin_min16(P->b, y0, y1);
}

// The search of a group of 16 lanes (positions u0 .. u0 + nl - 1): the surfaces, the load
// point, the tolerance, the lanes' bases and their float16 view, and the work counters.
typedef struct {
    __global const float *track, *slider;
    int nx, Ls, ny, u0, nl;
    double px, py, ex, ey, scale, tol;
    basis_t *B;
    ulong *cnt;
    int moved[16];  // the lanes that pivoted in the current super tile
    double floor[16];  // the lanes' thresholds: tol less the margin, infinite when done
    lanes16_t L;
} search_t;

inline float hmax16(float16 x)
{
    const float8 a = MAXV(x.lo, x.hi);
    const float4 b = MAXV(a.lo, a.hi);
    const float2 c = MAXV(b.lo, b.hi);
    return MAXV(c.x, c.y);
}

// Per lane, whether some pair of the tile of columns [i0, i0 + w) and rows [j0, j0 + h)
// (clipped at the slider's edges) may be above the plane: its column bound less the plane,
// against the threshold; tc, sc: the column extremes of its level, its row block r.
inline int16 column_test(const search_t *S, __global const float *tc,
                         __global const float *sc, int r, int i0, int w, int j0, int h)
{
    const float fx = (float)S->px, fy = (float)S->py;
    const int j1 = MINV(j0 + h, S->ny);
    const float16 m = column_bound16(tc + (size_t)r * S->nx + S->u0, sc + (size_t)r * S->Ls,
                                     i0, MINV(i0 + w, S->Ls), S->nl, &S->L.a, fx);
    return m - (S->L.h + lin_min16(S->L.b, j0 - fy, j1 - 1 - fy)) > S->L.t;
}

// The lanes of `mask` evaluate the pairs of the fine tile (f, c); a point above a lane's
// plane by more than tol enters its triangle.
inline void fine_tile(search_t *S, int f, int c, int16 mask)
{
    const int i0 = f * FINE_X, i1 = MINV(i0 + FINE_X, S->Ls), j0 = c * FINE_Y,
              j1 = MINV(j0 + FINE_Y, S->ny);
    for (int j = j0; j < j1; ++j) {
        PREFETCH(S->track + (size_t)j * S->nx + S->u0 + i0);
        PREFETCH(S->track + (size_t)j * S->nx + S->u0 + i1 + 14);
        PREFETCH(S->slider + (size_t)j * S->Ls + i0);
    }
    int pass[16], moved = 0;
    *(intu16 *)pass = mask;
    for (int v = 0; v < S->nl; ++v) {
        if (!pass[v]) continue;
        ++S->cnt[WORK_FINE_VISITS];
        basis_t *B = &S->B[v];
        const int u = S->u0 + v;
        const int at = most_violated_in_tile(S->track, S->nx, S->slider, S->Ls, u, i0, i1, j0,
                                             j1, B, S->px, S->py, S->tol,
                                             &S->cnt[WORK_EXACT_PAIRS]);
        if (at < 0 || !pivot(B, at, S->Ls, S->px, S->py)) continue;
        evaluate(B, S->track, S->nx, S->slider, S->Ls, u, S->px, S->py);
        ++S->cnt[WORK_PIVOTS];
        S->moved[v] = 1;
        S->floor[v] = S->tol - margin_of(B, S->ex, S->ey, S->scale);
        moved = 1;
    }
    if (moved) S->L = lanes_of_bases(S->B, S->floor);
}

// Per lane, a tile's rectangle bound less the plane's minimum over the tile: columns
// [x, x + w) and rows [y, y + h), clipped at the slider's edges; win: the window table of its
// level, its row block r; smin: its minimum.
inline float16 rect_excess16(const search_t *S, __global const float *win, int r, int x,
                             int w, int y, int h, float smin)
{
    const float fx = (float)S->px, fy = (float)S->py;
    const float x0 = x - fx, x1 = MINV(x + w, S->Ls) - 1 - fx;
    const float y0 = y - fy, y1 = MINV(y + h, S->ny) - 1 - fy;
    return bound16(win + (size_t)r * S->nx + x + S->u0, S->nl, smin)
           - plane_min16(&S->L, x0, x1, y0, y1);
}

// Whether some lane may have a pair of coarse tile (A, C) above its plane: the rectangle
// bound.
inline int coarse_bound(const search_t *S, const tables_t *T, int A, int C)
{
    return any16(rect_excess16(S, T->wc, C, A * COARSE_W, COARSE_W, C * COARSE_H, COARSE_H,
                               T->smin_c[C * T->ncx + A]) > S->L.t);
}

// The same for the strip of coarse column A in super row CS (its SUPER_Y coarse tiles).
inline int strip_bound(const search_t *S, const tables_t *T, int A, int CS)
{
    return !STRIPS
           || any16(rect_excess16(S, T->wst, CS, A * COARSE_W, COARSE_W, CS * SUPER_H, SUPER_H,
                                  T->smin_st[CS * T->ncx + A]) > S->L.t);
}

// Coarse tile (A, C), if its rectangle bound still passes: its column bound, then its fine
// tiles. The fine tiles' bounds are all taken first, their loads overlapping, with the
// planes as they are then; a lane that pivots in between is re-searched anyway (solve16).
inline void coarse_tile(search_t *S, const tables_t *T, int A, int C)
{
    if (!coarse_bound(S, T, A, C)) return;  // the planes have risen since
    ++S->cnt[WORK_COLUMN_BOUNDS];
    if (!any16(column_test(S, T->tcol_c, T->scol_c, C, A * COARSE_W, COARSE_W, C * COARSE_H,
                           COARSE_H)))
        return;
    const int f0 = A * COARSE_X, f1 = MINV(f0 + COARSE_X, T->nfx), c0 = C * COARSE_Y,
              c1 = MINV(c0 + COARSE_Y, T->nfy);
    for (int c = c0; c < c1; ++c)
        for (int i = f0 * FINE_X; i < MINV(f1 * FINE_X, S->Ls) + 16; i += 16)
            PREFETCH(T->tcol + (size_t)c * S->nx + S->u0 + i);
    int16 mask[COARSE_X * COARSE_Y];
    for (int c = c0; c < c1; ++c)
        for (int f = f0; f < f1; ++f) {
            mask[(c - c0) * COARSE_X + f - f0] =
                column_test(S, T->tcol, T->scol, c, f * FINE_X, FINE_X, c * FINE_Y, FINE_Y);
            ++S->cnt[WORK_FINE_BOUNDS];
        }
    for (int c = c0; c < c1; ++c)
        for (int f = f0; f < f1; ++f)
            if (any16(mask[(c - c0) * COARSE_X + f - f0]))
                fine_tile(S, f, c, mask[(c - c0) * COARSE_X + f - f0]);
}

// The lanes' largest slack over super tile (AS, CS): its bound minus the plane's minimum
// over it, minus the threshold (> 0: some lane must look inside).
inline float super_slack(const search_t *S, const tables_t *T, int AS, int CS)
{
    return hmax16(rect_excess16(S, T->ws, CS, AS * SUPER_W, SUPER_W, CS * SUPER_H, SUPER_H,
                                T->smin_s[CS * T->nsx + AS])
                  - S->L.t);
}

// Super tile (AS, CS), if some lane's slack is still positive: the bounds of its strips,
// then those of the coarse tiles of the strips that passed, then those coarse tiles. The
// bounds of a level are asked for together, so that their cache misses overlap.
inline void super_tile(search_t *S, const tables_t *T, int AS, int CS)
{
    ++S->cnt[WORK_SUPER_BOUNDS];
    if (!(super_slack(S, T, AS, CS) > 0)) return;
    const int A0 = AS * SUPER_X, nA = MINV(A0 + SUPER_X, T->ncx) - A0, C0 = CS * SUPER_Y,
              nC = MINV(C0 + SUPER_Y, T->ncy) - C0;
    for (int A = A0; A < A0 + nA && STRIPS; ++A)
        PREFETCH(T->wst + (size_t)CS * S->nx + A * COARSE_W + S->u0);
    for (int A = A0; A < A0 + nA; ++A) {
        if (!strip_bound(S, T, A, CS)) continue;
        for (int C = C0; C < C0 + nC; ++C)
            PREFETCH(T->wc + (size_t)C * S->nx + A * COARSE_W + S->u0);
        S->cnt[WORK_COARSE_BOUNDS] += nC;
        FOR_EACH_PASSING(C, C0, C0 + nC, coarse_bound(S, T, A, C), coarse_tile(S, T, A, C));
    }
}

// The HOT super tiles of the largest slack over the lanes, largest first, into hot[]; returns
// their number.
inline int hottest(search_t *S, const tables_t *T, int *hot)
{
    int n = 0;
    float slack[HOT];
    for (int t = 0; t < T->nsx * T->nsy; ++t) {
        const float s = super_slack(S, T, t % T->nsx, t / T->nsx);
        ++S->cnt[WORK_SUPER_BOUNDS];
        if (!(s > 0) || (n == HOT && !(s > slack[HOT - 1]))) continue;
        int k = MINV(n, HOT - 1);  // insertion
        for (; k > 0 && s > slack[k - 1]; --k) {
            hot[k] = hot[k - 1];
            slack[k] = slack[k - 1];
        }
        hot[k] = t;
        slack[k] = s;
        n = MINV(n + 1, HOT);
    }
    return n;
}

// Visits super tile t for the active lanes (clean[v] >= 0): clean[v] counts the super tiles
// visited since the lane's plane last moved. A lane whose count reaches every super tile has
// its proof, and retires (clean[v] = -1, its threshold infinite). Returns the lanes active.
inline int visit(search_t *S, const tables_t *T, int t, int *clean, int active)
{
    for (int v = 0; v < 16; ++v) S->moved[v] = 0;
    super_tile(S, T, t % T->nsx, t / T->nsx);
    int retired = 0;
    for (int v = 0; v < S->nl; ++v) {
        if (clean[v] < 0) continue;
        clean[v] = S->moved[v] ? 0 : clean[v] + 1;
        if (clean[v] == T->nsx * T->nsy) {
            clean[v] = -1;
            S->floor[v] = INFINITY;
            retired = 1;
            --active;
        }
    }
    if (retired) S->L = lanes_of_bases(S->B, S->floor);
    return active;
}

// Solves the group's lanes from their bases: sweeps over the super tiles, in the same cyclic
// order (the HOT tiles of the starting planes' largest slack first, then the others row by
// row), a branch and bound down to the pairs in each. A point above a lane's plane by more
// than tol enters its triangle at once: the plane rises, and the search goes on against it.
// A lane is done when a whole sweep's worth of consecutive super tiles (the ones since its
// last pivot) held no such point: that is the proof that its plane is above every point.
inline void solve16(search_t *S, const tables_t *T)
{
    const int nsup = T->nsx * T->nsy;
    int clean[16], hot[HOT], active = S->nl;
    for (int v = 0; v < 16; ++v) {
        clean[v] = v < S->nl ? 0 : -1;
        S->floor[v] = v < S->nl ? S->tol - margin_of(&S->B[v], S->ex, S->ey, S->scale)
                                : INFINITY;
    }
    S->L = lanes_of_bases(S->B, S->floor);
    const int nhot = hottest(S, T, hot);
    for (int sweep = 0; active; ++sweep) {
        if (sweep == MAX_SWEEPS) {
            S->cnt[WORK_STUCK] += active;
            return;
        }
        for (int k = 0; k < nhot && active; ++k) active = visit(S, T, hot[k], clean, active);
        for (int t = 0; t < nsup && active; ++t) {
            int is_hot = 0;
            for (int k = 0; k < nhot; ++k) is_hot |= hot[k] == t;
            if (!is_hot) active = visit(S, T, t, clean, active);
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

// Pivots B at position u on the neighbours of its vertices (the points within CLIMB grid
// steps), the most above its plane first, while one is above by more than tol: a support
// drifts from one position to the next to a nearby point of its asperity. Returns the pivots.
inline ulong climb(basis_t *B, int u, __global const float *track, int nx,
                   __global const float *slider, int Ls, int ny, double px, double py,
                   double tol)
{
    ulong pivots = 0;
    for (; pivots < MAX_PIVOTS; ++pivots) {
        int best = -1;
        double top = tol;
        for (int k = 0; k < 3; ++k) {
            const int i0 = B->at[k] % Ls, j0 = B->at[k] / Ls;
            for (int j = max(j0 - CLIMB, 0); j <= min(j0 + CLIMB, ny - 1); ++j)
                for (int i = i0 - CLIMB; i <= i0 + CLIMB; ++i) {
                    const double e = excess_of(B, track, nx, slider, Ls, u, i, j, px, py);
                    if (e > top) { top = e; best = j * Ls + i; }
                }
        }
        if (best < 0 || !pivot(B, best, Ls, px, py)) break;
        evaluate(B, track, nx, slider, Ls, u, px, py);
    }
    return pivots;
}

// The group's starting bases: per lane, the highest of the corner triangle and the warm
// starts from the previous group's final triangles prev (none for a run's first group), then
// pivots on the candidate supports (the group's fixed contacts and prev's supports) and on
// the neighbours of the vertices. Lanes past nl copy the last lane (their tests never pass).
inline void start16(search_t *S, const basis_t *prev, __global const int *contact,
                    const int *corner)
{
    __global const float *track = S->track, *slider = S->slider;
    const int nx = S->nx, Ls = S->Ls, u0 = S->u0, nl = S->nl;
    int cand_at[16 * 4], cand_from[16 * 4], ncand = 0;
    for (int w = 0; w < nl; ++w) {
        cand_at[ncand] = contact[2 * (u0 + w) + 1] * Ls + contact[2 * (u0 + w)];
        cand_from[ncand++] = u0 + w;
    }
    for (int w = 0; w < 16 * 3 && prev; ++w) {
        cand_at[ncand] = prev[w / 3].at[w % 3];
        cand_from[ncand++] = u0 - 16 + w / 3;
    }
    for (int v = 0; v < 16; ++v) {
        basis_t *B = &S->B[v];
        const int u = u0 + MINV(v, nl - 1);
        *B = (basis_t){{corner[0], corner[1], corner[2]}};
        evaluate(B, track, nx, slider, Ls, u, S->px, S->py);
        if (prev) {
            warm_start(B, &prev[15], v + 1, track, nx, slider, Ls, u, S->px, S->py);
            warm_start(B, &prev[v], 16, track, nx, slider, Ls, u, S->px, S->py);
        }
        if (v >= nl) continue;
        S->cnt[WORK_PIVOTS] += local_solve(B, u, cand_at, cand_from, ncand, track, nx, slider,
                                           Ls, S->px, S->py, S->tol);
        S->cnt[WORK_PIVOTS] += climb(B, u, track, nx, slider, Ls, S->ny, S->px, S->py,
                                     S->tol);
    }
}

// The work counters (WORK_<NAME>) of work-item g go to work[g * WORK_COUNTERS ...]: exact
// pairs, bounds per level, fine tiles evaluated exactly (per lane), pivots, and the positions
// that reached MAX_SWEEPS.
__kernel void tilt_scan(__global const float *track, const int nx,
                        __global const float *slider, const int Ls, const int ny,
                        TABLE_PARAMS, const int npos,
                        const double px, const double py, const double tol,
                        const double scale, const int c0, const int c1, const int c2,
                        __global const int *contact, __global double *plane,
                        __global int *support, __global double *weight, __global ulong *work)
{
    const int g = get_global_id(0), ubeg = g * RUN;
    if (ubeg >= npos) return;
    const int uend = min(ubeg + RUN, npos);
    const double ex = fmax(px, Ls - 1 - px), ey = fmax(py, ny - 1 - py);
    ulong cnt[WORK_COUNTERS] = {0};
    basis_t B[16], prev[16];
    const int corner[3] = {c0, c1, c2};
    const tables_t T = TABLES_OF_PARAMS;
    search_t S = {track, slider, nx, Ls, ny, 0, 0, px, py, ex, ey, scale, tol, B, cnt};
    for (int u0 = ubeg; u0 < uend; u0 += 16) {
        const int nl = min(16, uend - u0);
        S.u0 = u0;
        S.nl = nl;
        start16(&S, u0 > ubeg ? prev : 0, contact, corner);
        solve16(&S, &T);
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
    for (int k = 0; k < WORK_COUNTERS; ++k) work[WORK_COUNTERS * g + k] = cnt[k];
}

// out[g] = max |z[k]| over k in [g chunk, min(g chunk + chunk, n)): the partial maxima of
// the height scale (the host takes their maximum).
__kernel void abs_max(__global const float *z, const long n, const long chunk,
                      __global float *out)
{
    const long k0 = get_global_id(0) * chunk, k1 = min(k0 + chunk, n);
    float16 m = 0;
    float m1 = 0;
    long k = k0;
    for (; k + 16 <= k1; k += 16) {
        const float16 x = GLOAD16(z + k);
        m = MAXV(m, MAXV(x, -x));
    }
    for (; k < k1; ++k) m1 = MAXV(m1, MAXV(z[k], -z[k]));
    out[get_global_id(0)] = MAXV(m1, hmax16(m));
}
