// The pruned scan's tile tables as its searches read them: bb_scan (kernels/bounds.cl, which
// builds the tables and says why their float32 bounds are safe) and tilt_scan
// (kernels/tilt.cl). Build options: FINE_X, FINE_Y (fine tile, slider points), COARSE_X,
// COARSE_Y (coarse tile, fine tiles), SUPER_X, SUPER_Y (super tile, coarse tiles), STRIPS
// (bound the strips of a super tile before their coarse tiles).

#include "vec16.h"

#define COARSE_W (COARSE_X * FINE_X)  // coarse tile, slider points (columns x rows)
#define COARSE_H (COARSE_Y * FINE_Y)
#define SUPER_W (SUPER_X * COARSE_W)  // super tile, slider points
#define SUPER_H (SUPER_Y * COARSE_H)

// Per level, the window table (sliding maxima of the track's column maxima) and the tile
// minima of the rectangle bounds: super tiles (ws, smin_s), strips (wst, smin_st), coarse
// tiles (wc, smin_c); the column extremes of the column bounds per coarse row block (tcol_c,
// scol_c) and fine row block (tcol, scol); the tile counts along x and y per level.
typedef struct {
    __global const float *ws, *smin_s, *wst, *smin_st, *wc, *smin_c, *tcol_c, *scol_c, *tcol,
        *scol;
    int nsx, nsy, ncx, ncy, nfx, nfy;
} tables_t;

// The tables as kernel parameters, in the order of the host's PrunedScan._table_args, and
// the tables_t they make.
#define TABLE_PARAMS                                                                       \
    __global const float *ws, __global const float *smin_s, const int nsx, const int nsy,  \
    __global const float *wst, __global const float *smin_st,                              \
    __global const float *wc, __global const float *smin_c, const int ncx, const int ncy,  \
    __global const float *tcol_c, __global const float *scol_c,                            \
    __global const float *tcol, __global const float *scol, const int nfx, const int nfy
#define TABLES_OF_PARAMS                                                                   \
    {ws, smin_s, wst, smin_st, wc, smin_c, tcol_c, scol_c, tcol, scol, nsx, nsy, ncx, ncy, \
     nfx, nfy}

// Rectangle bounds of one tile at a group of 16 positions: w[v] - s for its nl positions,
// -FLT_MAX past them (the last group reads nothing past the last position).
inline float16 bound16(__global const float *w, int nl, float s)
{
    if (nl == 16) return GLOAD16(w) - (float16)(s);
    float tmp[16];
    for (int v = 0; v < 16; ++v) tmp[v] = v < nl ? w[v] - s : -FLT_MAX;
    return LOAD16(tmp);
}

// The column bound of tile columns [i0, i1) at a group of 16 positions: per lane v, the
// maximum over i of tc[i + v] - sc[i] (tc: the track's column maxima over the tile's row
// block, from the group's first position; sc: the slider's column minima there), -FLT_MAX
// past nl. With a plane's slopes along x (`slope`, per lane; 0: none) each column's term
// is less slope (i - x), x the plane's origin.
inline float16 column_bound16(__global const float *tc, __global const float *sc, int i0,
                              int i1, int nl, const float16 *slope, float x)
{
    float16 m = (float16)(-INFINITY);
    for (int i = i0; i < i1; ++i)
        m = MAXV(m, slope ? bound16(tc + i, nl, sc[i]) - *slope * (i - x)
                          : bound16(tc + i, nl, sc[i]));
    return m;
}

// Runs BODY for each k in [K0, K1) where TEST holds. The tests are taken 32 at a time before
// their bodies, without a branch per test, so that their loads overlap (most fail, and a
// branch per test stalls on each load); a body sees the search as the bodies before it left
// it, and tests again what it needs to.
#define FOR_EACH_PASSING(k, K0, K1, TEST, BODY)                                            \
    for (int k##_32 = (K0); k##_32 < (K1); k##_32 += 32) {                                 \
        uint k##_hits = 0;                                                                 \
        for (int k = k##_32; k < MINV(k##_32 + 32, (K1)); ++k)                             \
            k##_hits |= (uint)(TEST) << (k - k##_32);                                      \
        for (; k##_hits; k##_hits &= k##_hits - 1) {                                       \
            const int k = k##_32 + 31 - clz(k##_hits & -k##_hits);                         \
            BODY;                                                                          \
        }                                                                                  \
    }
