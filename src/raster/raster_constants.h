#ifndef HS_RASTER_CONSTANTS_H  // a guard, not #pragma once: glslang does not implement it
#define HS_RASTER_CONSTANTS_H
// Constants of the rasterizer, defined once for the CPU backend and the GLSL shaders (this
// file is plain preprocessor so that both can include it).
#define HS_TILE_SIZE 16
#define HS_TILE_PIXELS (HS_TILE_SIZE * HS_TILE_SIZE)
// 3 sigma: a Gaussian touches a pixel only where power = d^T Sigma^-1 d / 2 <= 9 / 2.
#define HS_MAX_POWER 4.5
#define HS_SIGMA_EXTENT 3.0
// Added to the diagonal of every 2D covariance (EWA low-pass, in px^2).
#define HS_COV2D_DILATION 0.3
// The EWA Jacobian is taken at the mean with x/z and y/z clamped to this many times the
// image's extent from the principal point (graphdeco's 1.3 tan(fov / 2)): far outside the view
// (x/z large, z small) the linearisation's x/z^2 terms grow without bound and would smear a
// Gaussian beside the camera over the whole image.
#define HS_EWA_GUARD_BAND 1.3
#define HS_ALPHA_MAX 0.99
#define HS_ALPHA_MIN (1.0 / 255.0)
// Blending stops before the transmittance would drop below this.
#define HS_T_MIN 1e-4

#endif  // HS_RASTER_CONSTANTS_H
