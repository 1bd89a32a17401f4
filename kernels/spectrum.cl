// Spectral fill of a Gaussian topography, and a white-noise (iid Gaussian) field.
//
// Both draw from Philox4x32-10 keyed by (seed) with counter (kx, ky, draw, surface) for the
// spectrum and (i, j, draw, surface | 0x80000000) for white noise: every value depends only on
// its own indices, so a seed gives the same surface on every device, backend and tiling.

#include <pyopencl-random123/philox.cl>

#define TWO_PI_F 6.28318530717958647692f

// Uniform in [0, 1) from the 24 high bits of a 32-bit word (exact in float32).
inline float unit_float(uint w) { return (float)(w >> 8) * 0x1.0p-24f; }

// The radial PSD inside its band (docs/conventions.md): S0 below kl, S0 (kl/k)^alpha above.
inline float psd_level(float k, float S0, float kl, float alpha)
{
    return k < kl ? S0 : S0 * pow(kl / k, alpha);
}

// Half spectrum F[iy, kx], kx = 0 .. ncols - 1, of an ny x nx surface with grid step dx: with
// ncols = nx/2 + 1 the layout of an inverse real FFT along x, whose inverse normalised by
// 1/(nx ny) gives z. A smaller ncols keeps only the band-limited columns (|kx| <= ks is a
// sixth of the axis): the values do not depend on ncols.
// The band kL <= |k| <= ks is decided on lattice indices, exactly and the same on every
// device: q = (kx wx)^2 + (ky wy)^2, with wx = ny/g, wy = nx/g (g = gcd(nx, ny)), is
// |k|^2 (nx ny dx / g)^2, and a mode is in the band when q_lo <= q <= q_hi (host-computed,
// clrough.model.LatticeBand). The slider's fundamental modes |k| = 1/L are always in it.
// The amplitude is the paper's Eq. (A), A = sqrt(nx ny S(|k|) / dx^2), with
// k = (kx / (nx dx), ky / (ny dx)) in cycles per length. Phases are uniform in [0, 2 pi).
// Hermitian symmetry: in the columns kx = 0 and kx = nx/2 both members of a pair (ky, -ky)
// are stored, so the member with ky < 0 takes minus the phase of its partner. Self-conjugate
// modes (k = 0 and Nyquist corners) are set to zero: the PSD vanishes there (kL > 0, ks is at
// most a sixth of Nyquist).
__kernel void fill_spectrum(__global float2 *F, const int nx, const int ny, const int ncols,
                            const float dx, const float S0, const float kl, const float alpha,
                            const long wx, const long wy, const long q_lo, const long q_hi,
                            const uint seed_lo, const uint seed_hi,
                            const uint draw, const uint surface)
{
    const int ix = get_global_id(0), iy = get_global_id(1);
    if (ix >= ncols || iy >= ny) return;

    const int ky = (2 * iy <= ny) ? iy : iy - ny;
    const long q = (ix * wx) * (ix * wx) + (ky * wy) * (ky * wy);
    const bool in_band = q >= q_lo && q <= q_hi;

    const bool own_column = (ix == 0) || (2 * ix == nx);
    const bool self_conjugate = own_column && (ky == 0 || 2 * ky == ny);
    const int sign = (own_column && ky < 0) ? -1 : 1;

    float2 value = (float2)(0.0f, 0.0f);
    if (in_band && !self_conjugate) {
        const float k = hypot(ix / (nx * dx), ky / (ny * dx));
        const float S = psd_level(k, S0, kl, alpha);
        philox4x32_ctr_t ctr = {{(uint)ix, (uint)(sign * ky), draw, surface}};
        philox4x32_key_t key = {{seed_lo, seed_hi}};
        const philox4x32_ctr_t r = philox4x32(ctr, key);
        const float phase = sign * TWO_PI_F * unit_float(r.v[0]);
        const float A = sqrt((float)nx * (float)ny * S) / dx;
        value = (float2)(A * cos(phase), A * sin(phase));
    }
    F[(size_t)iy * ncols + ix] = value;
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
