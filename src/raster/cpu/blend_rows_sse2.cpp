// The row-vectorized float blends of blend_rows.h compiled for sse2 (flags in CMakeLists.txt).
#define HS_SIMD_NAMESPACE sse2
#include "raster/cpu/blend_rows.h"
