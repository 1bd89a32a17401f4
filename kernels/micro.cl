// Attainable subtract+max throughput of a device: the brute scan's inner operation on
// registers only (no loads), 4 independent float16 accumulators per work-item as in scan.cl.
// One iteration is 4 x 16 = 64 pairs per work-item.

__kernel void subtract_max(__global float *out, const int iterations, const float s)
{
    float16 a = (float16)(get_global_id(0) * 1e-7f)
              + (float16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    float16 b0 = (float16)(-FLT_MAX), b1 = b0, b2 = b0, b3 = b0;
    for (int i = 0; i < iterations; ++i) {
        b0 = max(b0, a - s);
        b1 = max(b1, a - (s + 1.0f));
        b2 = max(b2, a - (s + 2.0f));
        b3 = max(b3, a - (s + 3.0f));
        a += (float16)(1e-7f);
    }
    const float16 m = max(max(b0, b1), max(b2, b3));
    out[get_global_id(0)] = m.s0 + m.s5 + m.sa + m.sf;  // keeps every lane live
}
