// Spectral fill of a Gaussian topography, and a white-noise (iid Gaussian) field.
//
// Both draw from Philox4x32-10 keyed by (seed) with counter (kx, ky, draw, surface) for the
// spectrum and (i, j, draw, surface | 0x80000000) for white noise: every value depends only on
// its own indices, so a seed gives the same surface on every device, backend and tiling.

#include <pyopencl-random123/philox.cl>

#define TWO_PI_F 6.28318530717958647692f

// Uniform in [0, 1) from the 24 high bits of a 32-bit word (exact in float32).
inline float unit_float(uint w) { return (float)(w >> 8) * 0x1.0p-24f; }

// Half spectrum F[t, kx], kx = 0 .. ncols - 1, of an ny x nx surface with grid step dx. Row t
// holds ky = t for t < pos_rows, else ky = t - rows: with pos_rows = ny/2 + 1 and rows = ny
// the layout of an inverse FFT (row t is ky mod ny), and with ncols = nx/2 + 1 that of an
// inverse real FFT along x, whose inverse normalised by 1/(nx ny) gives z. Fewer columns and
// rows keep only the band |kx|, |ky| <= ks (a sixth of each axis): the rows ky = 0 .. K, then
// -K .. -1, with pos_rows = K + 1 and rows = 2 K + 1. The values do not depend on the layout.
// The band kL <= |k| <= ks is decided on lattice indices, exactly and the same on every
// device: q = (kx wx)^2 + (ky wy)^2, with wx = ny/g, wy = nx/g (g = gcd(nx, ny)), is
// |k|^2 (nx ny dx / g)^2, and a mode is in the band when q_lo <= q <= q_hi (host-computed,
// clrough.model.LatticeBand). The slider's fundamental modes |k| = 1/L are always in it.
// The amplitude is the paper's Eq. (A), A = sqrt(nx ny S(|k|)) / dx, with
// k = (kx / (nx dx), ky / (ny dx)) in cycles per length: A0 = sqrt(nx ny S0) / dx on the
// plateau (|k| < kl), A0 (kl^2 / |k|^2)^(alpha/4) above, with |k|^2 = q inv_scale2 (exp2 and
// log2 instead of pow, which costs PoCL ~4x more). Phases are uniform in [0, 2 pi).
// Hermitian symmetry: in the columns kx = 0 and kx = nx/2 both members of a pair (ky, -ky)
// are stored, so the member with ky < 0 takes minus the phase of its partner. Self-conjugate
// modes (k = 0 and Nyquist corners) are set to zero: the PSD vanishes there (kL > 0, ks is at
// most a sixth of Nyquist).
__kernel void fill_spectrum(__global float2 *F, const int nx, const int ny, const int ncols,
                            const int pos_rows, const int rows,
                            const float A0, const float kl2, const float inv_scale2,
                            const float quarter_alpha,
                            const long wx, const long wy, const long q_lo, const long q_hi,
                            const uint seed_lo, const uint seed_hi,
                            const uint draw, const uint surface)
{
    const int ix = get_global_id(0), t = get_global_id(1);
    if (ix >= ncols || t >= rows) return;

    const int ky = t < pos_rows ? t : t - rows;
    const long q = (ix * wx) * (ix * wx) + (ky * wy) * (ky * wy);
    const bool in_band = q >= q_lo && q <= q_hi;

    const bool own_column = (ix == 0) || (2 * ix == nx);
    const bool self_conjugate = own_column && (ky == 0 || 2 * ky == ny);
    const int sign = (own_column && ky < 0) ? -1 : 1;

    float2 value = (float2)(0.0f, 0.0f);
    if (in_band && !self_conjugate) {
        const float ratio = kl2 / ((float)q * inv_scale2);  // (kl / |k|)^2
        const float A = ratio > 1.0f ? A0 : A0 * exp2(quarter_alpha * log2(ratio));
        philox4x32_ctr_t ctr = {{(uint)ix, (uint)(sign * ky), draw, surface}};
        philox4x32_key_t key = {{seed_lo, seed_hi}};
        const philox4x32_ctr_t r = philox4x32(ctr, key);
        const float turns = 2.0f * unit_float(r.v[0]);  // phase / pi, in [0, 2)
        value = (float2)(A * cospi(turns), sign * A * sinpi(turns));
    }
    F[(size_t)t * ncols + ix] = value;
}

// iid standard Gaussian heights by Box-Muller on one Philox draw per point: rows y0 .. y1 - 1
// of the surface, z[j - y0, i].
__kernel void fill_white(__global float *z, const int nx, const int y0, const int y1,
                         const uint seed_lo, const uint seed_hi,
                         const uint draw, const uint surface)
{
    const int i = get_global_id(0), j = y0 + get_global_id(1);
    if (i >= nx || j >= y1) return;
    philox4x32_ctr_t ctr = {{(uint)i, (uint)j, draw, surface | 0x80000000u}};
    philox4x32_key_t key = {{seed_lo, seed_hi}};
    const philox4x32_ctr_t r = philox4x32(ctr, key);
    const float u1 = 1.0f - unit_float(r.v[0]);  // in (0, 1]: log is finite
    const float u2 = unit_float(r.v[1]);
    z[(size_t)(j - y0) * nx + i] = sqrt(-2.0f * log(u1)) * cos(TWO_PI_F * u2);
}

// The row pass's input of a device FFT: padded[r, c] = columns[y0 + r, c] for the kept
// columns c < ncols of the ny rows, zero for the other columns up to nx/2 (the spectrum is
// zero there) and for rows past ny.
__kernel void pad_columns(__global const float2 *columns, const int ncols, const int ny,
                          const int y0, __global float2 *padded, const int width,
                          const int rows)
{
    const int c = get_global_id(0), r = get_global_id(1);
    if (c >= width || r >= rows) return;
    const bool kept = c < ncols && y0 + r < ny;
    padded[(size_t)r * width + c] = kept ? columns[(size_t)(y0 + r) * ncols + c]
                                         : (float2)(0.0f, 0.0f);
}
