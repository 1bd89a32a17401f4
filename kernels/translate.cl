// Johnson's translation of Gaussian heights (clrough.model.johnson), in place, pointwise:
// h = A F(B g + C) + D with F (clrough.model.johnson.FORMS) sinh (SU), tanh (SB near the
// normal: the logistic less 1/2, as tanh(u/2)/2), expm1 (SL: the exponential less 1) or the
// logistic (SB far from the normal), the coefficients from Johnson.coefficients (the
// track's T(g), or the slider's -T(-g)).
//
// A work-item translates 16 consecutive heights as one float16 vector; the last one, past
// n, pads its lanes with zeros, so every height goes through the same vector code: its value
// depends on its own height only, and any slab of rows gives the same bits as the whole
// surface. Only exp is taken from the OpenCL library: PoCL's sinh, tanh and expm1 are scalar
// calls, ~15x slower than its vector exp (they would cost more than the generation itself).
// sinh is a Taylor polynomial below |u| = 1/2 (error < u^11/11! ~ 3e-11 relative, under
// float32's rounding) and (e^u - e^-u)/2 above (no cancellation there); tanh and expm1 are
// written through it without cancellation: tanh = s/sqrt(1 + s^2) (+-1 past |u| = 9, where
// s^2 would lose it), expm1(u) = 2 sinh(u/2) e^(u/2).

#include "vec16.h"

#define FORM_SINH 0
#define FORM_TANH 1
#define FORM_EXPM1 2

inline float16 sinh16(const float16 u)
{
    const float16 u2 = u * u;
    const float16 series = u * (1.0f + u2 * (1.0f / 6.0f + u2 * (1.0f / 120.0f + u2 * (
        1.0f / 5040.0f + u2 * (1.0f / 362880.0f)))));
    const float16 e = exp(u);
    return select(0.5f * (e - 1.0f / e), series, isless(fabs(u), (float16)(0.5f)));
}

inline float16 translated(const float16 g, const int form, const float A, const float B,
                          const float C, const float D)
{
    const float16 u = B * g + C;
    float16 f;
    if (form == FORM_SINH) {
        f = sinh16(u);
    } else if (form == FORM_TANH) {
        const float16 s = sinh16(u);
        f = select(copysign((float16)(1.0f), u), s / sqrt(1.0f + s * s),
                   isless(fabs(u), (float16)(9.0f)));
    } else if (form == FORM_EXPM1) {
        f = 2.0f * sinh16(0.5f * u) * exp(0.5f * u);
    } else {
        f = 1.0f / (1.0f + exp(-u));
    }
    return A * f + D;
}

__kernel void translate(__global float *h, const int n, const int form,
                        const float A, const float B, const float C, const float D)
{
    const int i0 = 16 * get_global_id(0);
    if (i0 >= n) return;
    if (i0 + 16 <= n) {
        GSTORE16(translated(GLOAD16(h + i0), form, A, B, C, D), h + i0);
        return;
    }
    float tail[16];
    for (int k = 0; k < 16; k++)
        tail[k] = i0 + k < n ? h[i0 + k] : 0.0f;
    STORE16(translated(LOAD16(tail), form, A, B, C, D), tail);
    for (int k = 0; i0 + k < n; k++)
        h[i0 + k] = tail[k];
}
