// Vector helpers. The pocl-binary-distribution build calls vload16, vstore16, any, max and
// isgreaterequal out of line (a function call per use in the hot loops); these are plain
// language operations that the compiler inlines. LOAD16/STORE16: 16 floats at any 4-byte
// aligned address (an unaligned vector load on x86). MAXV is max for non-NaN operands
// (there are none here). ANY16: any lane of a comparison result set.
typedef float floatu16 __attribute__((ext_vector_type(16), aligned(4)));
typedef int intu16 __attribute__((ext_vector_type(16), aligned(4)));
#define LOAD16(p) (*(const floatu16 *)(p))
#define GLOAD16(p) (*(__global const floatu16 *)(p))
#define STORE16(v, p) (*(floatu16 *)(p) = (v))
#define GSTORE16(v, p) (*(__global floatu16 *)(p) = (v))
#define MAXV(a, b) ((a) > (b) ? (a) : (b))
#define MINV(a, b) ((a) < (b) ? (a) : (b))
inline int any16(int16 m)
{
    const int8 a = m.lo | m.hi;
    const int4 b = a.lo | a.hi;
    const int2 c = b.lo | b.hi;
    return (c.x | c.y) != 0;
}

