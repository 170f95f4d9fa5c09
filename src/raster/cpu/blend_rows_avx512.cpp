// The row-vectorized float blends of blend_rows.h compiled for avx512 (flags in CMakeLists.txt).
#define HS_SIMD_NAMESPACE avx512
#include "raster/cpu/blend_rows.h"
