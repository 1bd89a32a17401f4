// The slider's form added to its rows of roughness (clrough/surface/form.py).
// Heights are the slider's face seen from the track, so a curved slider's face recedes from
// the track away from its apex: the sag is added. No contraction into fma: the numpy twin
// (SliderForm.sag_rows) rounds each product and sum exactly as written here.
#pragma OPENCL FP_CONTRACT OFF

// rows[j, i] += cx (i - centre_x)^2 + cy (y0 + j - centre_y)^2, for a slab of rows y0 ...
// of an Ls-wide slider: a parabolic sag, cx and cy in height units per grid step squared.
__kernel void add_parabola(__global float *rows, const int Ls, const int y0,
                           const float centre_x, const float centre_y,
                           const float cx, const float cy)
{
    const int i = get_global_id(0), j = get_global_id(1);
    const float di = (float)i - centre_x, dj = (float)(y0 + j) - centre_y;
    const float sag = cx * (di * di) + cy * (dj * dj);
    rows[(size_t)j * Ls + i] += sag;
}

// rows[k] += form[k]: a tabulated form's rows of the same slab (height units).
__kernel void add_rows(__global float *rows, __global const float *form)
{
    const size_t k = get_global_id(0);
    rows[k] += form[k];
}
