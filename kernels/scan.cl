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
// Layout: a work-group of WG work-items covers WG * VW consecutive positions (each work-item
// VW of them, as floatVW accumulators: one SIMD register on AVX-512) and a band of slider
// rows (dimension 1), so a GPU has enough work-groups; reduce_bands takes the maximum over
// bands. Four accumulators break the dependency chain of the maxima. The slider row chunk
// and the track segment it meets are staged in local memory.

#ifndef WG
#define WG 32
#endif
#define VW 16
#define CHUNK 256
#define SPAN (WG * VW)

__kernel __attribute__((reqd_work_group_size(WG, 1, 1)))
void scan_brute(__global const float *track, const int track_nx,
                __global const float *slider, const int Ls,
                const int npos, const int rows_per_band,
                __global float *partial)
{
    __local float t_loc[CHUNK + SPAN];
    __local float s_loc[CHUNK];
    const int lid = get_local_id(0);
    const int u0 = get_group_id(0) * SPAN;
    const int band = get_group_id(1);
    const int j0 = band * rows_per_band;
    const int j1 = min(j0 + rows_per_band, Ls);

    float16 b0 = (float16)(-FLT_MAX), b1 = b0, b2 = b0, b3 = b0;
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
            const __local float *t = t_loc + lid * VW;
            for (int c = 0; c < nc4; c += 4) {
                b0 = max(b0, vload16(0, t + c) - (float16)(s_loc[c]));
                b1 = max(b1, vload16(0, t + c + 1) - (float16)(s_loc[c + 1]));
                b2 = max(b2, vload16(0, t + c + 2) - (float16)(s_loc[c + 2]));
                b3 = max(b3, vload16(0, t + c + 3) - (float16)(s_loc[c + 3]));
            }
            for (int c = nc4; c < nc; ++c)
                b0 = max(b0, vload16(0, t + c) - (float16)(s_loc[c]));
        }
    }
    float values[VW];
    vstore16(max(max(b0, b1), max(b2, b3)), 0, values);
    for (int v = 0; v < VW; ++v) {
        const int u = u0 + lid * VW + v;
        if (u < npos) partial[(size_t)band * npos + u] = values[v];
    }
}

// d0[u] = max over bands of partial[band, u].
__kernel void reduce_bands(__global const float *partial, const int bands, const int npos,
                           __global float *d0)
{
    const int u = get_global_id(0);
    if (u >= npos) return;
    float best = partial[u];
    for (int b = 1; b < bands; ++b)
        best = max(best, partial[(size_t)b * npos + u]);
    d0[u] = best;
}
