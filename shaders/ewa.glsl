// The point where the EWA Jacobian J is evaluated: the GLSL twin of ewa_point in
// src/raster/cpu/pipeline.h. The camera-space mean with x/z and y/z clamped to
// HS_EWA_GUARD_BAND x the image's extent on each side of the principal point, as
// x_j = clamp(x / z) z, y_j = clamp(y / z) z, with their derivatives (x_j depends on x when not
// clamped, on z alone when clamped). J = [[fx/z, 0, -fx x_j/z^2], [0, fy/z, -fy y_j/z^2]].
// Without the clamp a Gaussian beside the camera, just in front of the near plane, gets a
// footprint thousands of pixels wide and veils the whole image.
#ifndef HS_EWA_GLSL
#define HS_EWA_GLSL
#include "raster_constants.h"

struct EwaPoint {
  float x, y;          // x_j, y_j
  float dx_dx, dx_dz;  // dx_j/dx, dx_j/dz
  float dy_dy, dy_dz;  // dy_j/dy, dy_j/dz
};

EwaPoint ewa_point(float fx, float fy, float cx, float cy, uint width, uint height, vec3 p) {
  const float band = float(HS_EWA_GUARD_BAND);
  const float lo_x = -band * (cx + 0.5) / fx;
  const float hi_x = band * (float(width) - 0.5 - cx) / fx;
  const float lo_y = -band * (cy + 0.5) / fy;
  const float hi_y = band * (float(height) - 0.5 - cy) / fy;
  EwaPoint e;
  const float tx = p.x / p.z, ty = p.y / p.z;
  if (tx < lo_x) { e.x = lo_x * p.z; e.dx_dx = 0.0; e.dx_dz = lo_x; }
  else if (tx > hi_x) { e.x = hi_x * p.z; e.dx_dx = 0.0; e.dx_dz = hi_x; }
  else { e.x = p.x; e.dx_dx = 1.0; e.dx_dz = 0.0; }
  if (ty < lo_y) { e.y = lo_y * p.z; e.dy_dy = 0.0; e.dy_dz = lo_y; }
  else if (ty > hi_y) { e.y = hi_y * p.z; e.dy_dy = 0.0; e.dy_dz = hi_y; }
  else { e.y = p.y; e.dy_dy = 1.0; e.dy_dz = 0.0; }
  return e;
}

#endif
