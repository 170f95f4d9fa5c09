// Shared by the mapping loss's shaders (mapping_loss_*.comp, host: train/vulkan/mapping_loss.h):
// the tile geometry of the SSIM filters and the SSIM constants of src/losses/ssim_loss.cpp.
#ifndef HS_MAPPING_LOSS_GLSL
#define HS_MAPPING_LOSS_GLSL

// The SSIM window: 11 taps (radius 5), its weights in the push constants (computed on the host
// exactly as src/losses/gaussian_window.cpp, normalised in double, then rounded to float).
#define HS_ML_RADIUS 5
#define HS_ML_TAPS 11
// One 16 x 16 workgroup per tile of pixels; a tile's filters read a 26 x 26 apron (the tile
// with 5 pixels each side), taken as 0 outside the image (the "same"-size filter's zero
// padding: a row or column of zeros adds nothing, exactly as the CPU drops those taps).
#define HS_ML_TILE 16u
#define HS_ML_SPAN 26u
#define HS_ML_APRON (HS_ML_SPAN * HS_ML_SPAN)
#define HS_ML_ROWS (HS_ML_SPAN * HS_ML_TILE)  // the row pass's outputs: 26 rows x 16 columns
#define HS_ML_INVOCATIONS 256u

// SSIM's stabilising constants, C1 = 0.01^2, C2 = 0.03^2.
#define HS_ML_C1 1.0e-4
#define HS_ML_C2 9.0e-4

// sign(a - b) as the CPU's L1 gradient: 0 where a == b (compared, not subtracted, so a
// flushed tiny difference cannot change it).
float hs_ml_sign(float a, float b) { return a > b ? 1.0 : (a < b ? -1.0 : 0.0); }

// A valid observed depth: > 0 and finite. Both comparisons are ordered, so NaN fails them.
bool hs_ml_valid_depth(float d) { return d > 0.0 && d < uintBitsToFloat(0x7f800000u); }

#endif
