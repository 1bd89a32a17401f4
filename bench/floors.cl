// The floors bench/nongauss.py compares the translation (kernels/translate.cl) with: the
// same work-items, loads and stores (vec16.h is prepended by the bench), in place.
//   pass_only: h = one h (one = 1 at run time, so the compiler cannot drop the store): the
//              memory traffic of any separate pass over the heights, with no arithmetic;
//   exp_only:  h = exp(one h): the cheapest transcendental a translation needs (Johnson's
//              SU, SB and SL all take at least one exp per height).

__kernel void pass_only(__global float *h, const int n, const float one)
{
    const int i0 = 16 * get_global_id(0);
    if (i0 + 16 <= n) {
        GSTORE16(one * GLOAD16(h + i0), h + i0);
        return;
    }
    for (int i = i0; i < n; i++) h[i] = one * h[i];
}

__kernel void exp_only(__global float *h, const int n, const float one)
{
    const int i0 = 16 * get_global_id(0);
    if (i0 + 16 <= n) {
        GSTORE16(exp(one * GLOAD16(h + i0)), h + i0);
        return;
    }
    for (int i = i0; i < n; i++) h[i] = exp(one * h[i]);
}
