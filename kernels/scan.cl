// Brute-force separation at single-point contact:
//     d0[u] = max over (j, i) of track[j, i + u] - slider[j, i],   u = 0 .. npos - 1.
//
// Exactness: each pair is one IEEE float32 subtraction (correctly rounded) and max is exact,
// so the result is bit-identical to the numpy reference whatever the order of the maxima.
// That holds only if the program is built without -cl-fast-relaxed-math,
// -cl-finite-math-only or -cl-unsafe-math-optimizations (they allow reassociation and
// approximations), and there is no multiply here for -cl-mad-enable or FMA contraction to
// fuse. OpenCL's `max` (not `fmax`, which is about half as fast through PoCL) is exact for
// finite arguments; the host checks that heights are finite with |z| <= 1e38, so no
// difference overflows, and -FLT_MAX (not -inf) starts the maxima.
//
// Layout: a work-group of WG work-items covers WG * VW consecutive positions and a band of
// slider rows (dimension 1), so a GPU has enough work-groups; reduce_bands takes the maximum
// over bands. Each work-item holds VW positions as floatVW accumulators; four accumulators
// break the dependency chain of the maxima. The slider row chunk and the track segment it
// meets are staged in local memory. Which VW positions a work-item holds is the kernel
// shape (the host's SHAPE_GPU define):
//   cpu: VW consecutive positions, one unaligned vector load per slider point (one SIMD
//        register on AVX-512);
//   gpu: positions lid, lid + WG, lid + 2 WG, ...: at each load the work-items of a group
//        read consecutive local addresses (no bank conflicts) and one slider value
//        (a broadcast).
// Either way each lane meets the same pairs in the same order, so d0 and the contact rows
// are the same bits.
//
// Contact point (i, j) of the maximum, ties broken by the smallest j, then the smallest i
// (the order of j * Ls + i). The hot loop stays as it was: once per slider row each
// work-item compares its running maximum with the one before the row, and keeps the row
// where it last grew strictly -- the first row holding the band's maximum (a few vector ops
// per row against Ls per row, so the throughput is unchanged). reduce_bands then picks the
// first band holding d0 and scans that single row for the smallest i (Ls pairs per position,
// against Ls^2 in the scan). d0 = -0 is returned as +0 (`+ 0.0f`): the two compare equal,
// and the pruned scan and the numpy reference canonicalise the same way.

#ifndef WG
#define WG 32
#endif
#define VW 16
#define CHUNK 256
#define SPAN (WG * VW)
#ifndef SHAPE_GPU
#define SHAPE_GPU 0
#endif

#if SHAPE_GPU
#define LANE_STRIDE WG  // local-memory distance between a work-item's positions
#define FIRST_LANE(lid) (lid)
#define POSITIONS(t) ((float16)((t)[0], (t)[WG], (t)[2 * WG], (t)[3 * WG], (t)[4 * WG],       \
    (t)[5 * WG], (t)[6 * WG], (t)[7 * WG], (t)[8 * WG], (t)[9 * WG], (t)[10 * WG],            \
    (t)[11 * WG], (t)[12 * WG], (t)[13 * WG], (t)[14 * WG], (t)[15 * WG]))
#else
#define LANE_STRIDE 1
#define FIRST_LANE(lid) ((lid) * VW)
#define POSITIONS(t) vload16(0, (t))
#endif

__kernel __attribute__((reqd_work_group_size(WG, 1, 1)))
void scan_brute(__global const float *track, const int track_nx,
                __global const float *slider, const int Ls, const int ny,
                const int npos, const int rows_per_band,
                __global float *partial, __global int *partial_row)
{
    __local float t_loc[CHUNK + SPAN];
    __local float s_loc[CHUNK];
    const int lid = get_local_id(0);
    const int u0 = get_group_id(0) * SPAN;
    const int band = get_group_id(1);
    const int j0 = band * rows_per_band;
    const int j1 = min(j0 + rows_per_band, ny);

    float16 b0 = (float16)(-FLT_MAX), b1 = b0, b2 = b0, b3 = b0;
    float16 before = b0;      // running maximum before the current row
    int16 row = (int16)(j0);  // first row where the running maximum reached its value
    for (int j = j0; j < j1; ++j) {
        __global const float *t_row = track + (size_t)j * track_nx;
        __global const float *s_row = slider + (size_t)j * Ls;
        for (int i0 = 0; i0 < Ls; i0 += CHUNK) {
            const int nc = min(CHUNK, Ls - i0);
            const int nc4 = nc & ~3;
            barrier(CLK_LOCAL_MEM_FENCE);
            for (int c = lid; c < nc; c += WG)
                s_loc[c] = s_row[i0 + c];
            for (int c = lid; c < nc + SPAN; c += WG) {
                const int x = u0 + i0 + c;  // beyond the track: only positions >= npos see it
                t_loc[c] = x < track_nx ? t_row[x] : 0.0f;
            }
            barrier(CLK_LOCAL_MEM_FENCE);
            const __local float *t = t_loc + FIRST_LANE(lid);
            for (int c = 0; c < nc4; c += 4) {
                b0 = max(b0, POSITIONS(t + c) - (float16)(s_loc[c]));
                b1 = max(b1, POSITIONS(t + c + 1) - (float16)(s_loc[c + 1]));
                b2 = max(b2, POSITIONS(t + c + 2) - (float16)(s_loc[c + 2]));
                b3 = max(b3, POSITIONS(t + c + 3) - (float16)(s_loc[c + 3]));
            }
            for (int c = nc4; c < nc; ++c)
                b0 = max(b0, POSITIONS(t + c) - (float16)(s_loc[c]));
        }
        const float16 now = max(max(b0, b1), max(b2, b3));
        row = select(row, (int16)(j), isgreater(now, before));
        before = now;
    }
    float values[VW];
    int rows[VW];
    vstore16(before, 0, values);
    vstore16(row, 0, rows);
    for (int v = 0; v < VW; ++v) {
        const int u = u0 + FIRST_LANE(lid) + v * LANE_STRIDE;
        if (u < npos) {
            partial[(size_t)band * npos + u] = values[v];
            partial_row[(size_t)band * npos + u] = rows[v];
        }
    }
}

// d0[u] = max over bands of partial[band, u]; contact[u] = (i, j): j is the first row of the
// first band holding d0, i the smallest column of that row where the pair equals d0 (one
// always does: it is the same IEEE subtraction as in scan_brute).
__kernel void reduce_bands(__global const float *partial, __global const int *partial_row,
                           const int bands, const int npos,
                           __global const float *track, const int track_nx,
                           __global const float *slider, const int Ls,
                           __global float *d0, __global int *contact)
{
    const int u = get_global_id(0);
    if (u >= npos) return;
    float best = partial[u];
    int j = partial_row[u];
    for (int b = 1; b < bands; ++b) {
        const float v = partial[(size_t)b * npos + u];
        if (v > best) {
            best = v;
            j = partial_row[(size_t)b * npos + u];
        }
    }
    __global const float *t_row = track + (size_t)j * track_nx + u;
    __global const float *s_row = slider + (size_t)j * Ls;
    int i = 0;
    while (i < Ls - 1 && !(t_row[i] - s_row[i] == best))
        ++i;
    d0[u] = best + 0.0f;
    contact[2 * u] = i;
    contact[2 * u + 1] = j;
}
