// Johnson's translation of Gaussian heights (clrough.model.johnson), in place, pointwise:
// h = A F(B g + C) + D with F (clrough.model.johnson.FORMS) sinh (SU), tanh (SB near the
// normal: the logistic less 1/2, as tanh(u/2)/2), expm1 (SL: the exponential less 1) or the
// logistic (SB far from the normal), the coefficients from Johnson.coefficients (the
// track's T(g), or the slider's -T(-g)). Each value depends on its own height only, so any
// slab of rows gives the same bits as the whole surface.

#define FORM_SINH 0
#define FORM_TANH 1
#define FORM_EXPM1 2

__kernel void translate(__global float *h, const int n, const int form,
                        const float A, const float B, const float C, const float D)
{
    const int i = get_global_id(0);
    if (i >= n) return;
    const float u = B * h[i] + C;
    const float f = form == FORM_SINH ? sinh(u) : form == FORM_TANH ? tanh(u)
                  : form == FORM_EXPM1 ? expm1(u) : 1.0f / (1.0f + exp(-u));
    h[i] = A * f + D;
}
