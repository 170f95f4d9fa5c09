#version 450
// Stage 1, project_gaussians (src/raster/cpu/project.cpp): project + cull, one invocation per
// Gaussian. The mean goes to the camera and the image; the isotropic covariance r^2 I goes
// through the EWA approximation J (r^2 I) J^T plus 0.3 px^2; the exact bounding box of the
// 3-sigma ellipse gives the pixel box and the number of tiles touched (0 = culled). Same
// operations in the same order as the CPU (`precise`: no fused multiply-adds).
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "camera.glsl"
#include "ewa.glsl"

layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Means { float means[]; };          // 3N
layout(std430, binding = 1) readonly buffer LogRadii { float log_radii[]; };   // N
layout(std430, binding = 2) readonly buffer OpacityLogits { float opacity_logits[]; };  // N
layout(std430, binding = 3) writeonly buffer PCam { float p_cam[]; };          // 3N
layout(std430, binding = 4) writeonly buffer Mean2d { float mean2d[]; };       // 2N
layout(std430, binding = 5) writeonly buffer Cov2d { float cov2d[]; };         // 3N
layout(std430, binding = 6) writeonly buffer Conic { float conic[]; };         // 3N
layout(std430, binding = 7) writeonly buffer Opacity { float opacity[]; };     // N
layout(std430, binding = 8) writeonly buffer PixelBox { int pixel_box[]; };    // 4N
layout(std430, binding = 9) writeonly buffer TilesTouched { uint tiles_touched[]; };  // N
layout(std430, binding = 10) buffer Counters { uint counters[]; };             // [0] visible

// host: vk::ProjectPush
layout(push_constant) uniform Push {
  HsCamera camera;
  uint count;
} pc;

shared uint s_visible;

bool finite(float x) { return !isnan(x) && !isinf(x); }

void main() {
  if (gl_LocalInvocationID.x == 0u) s_visible = 0u;
  barrier();
  const uint i = hs_global_index();
  if (i < pc.count) {
    tiles_touched[i] = 0u;
    const float m0 = means[3 * i], m1 = means[3 * i + 1], m2 = means[3 * i + 2];
    const mat4 T = pc.camera.world_to_camera;
    const float fx = pc.camera.intrinsics.x, fy = pc.camera.intrinsics.y;
    const float cx = pc.camera.intrinsics.z, cy = pc.camera.intrinsics.w;
    const uint width = pc.camera.size.x, height = pc.camera.size.y;
    precise float x = T[0][0] * m0 + T[1][0] * m1 + T[2][0] * m2 + T[3][0];
    precise float y = T[0][1] * m0 + T[1][1] * m1 + T[2][1] * m2 + T[3][1];
    precise float z = T[0][2] * m0 + T[1][2] * m1 + T[2][2] * m2 + T[3][2];
    p_cam[3 * i] = x;
    p_cam[3 * i + 1] = y;
    p_cam[3 * i + 2] = z;
    // The near plane also rejects NaN.
    if (z >= pc.camera.near_plane) {
      const float r = exp(log_radii[i]);
      const float inv_z = 1.0 / z;
      precise float u = fx * x * inv_z + cx;
      precise float v = fy * y * inv_z + cy;
      // J = [[fx/z, 0, -fx x_j/z^2], [0, fy/z, -fy y_j/z^2]] at the guard-band-clamped point
      // (ewa_point); Sigma2D = r^2 J J^T + dilation I.
      const EwaPoint e = ewa_point(fx, fy, cx, cy, width, height, vec3(x, y, z));
      precise float j00 = fx * inv_z, j02 = -fx * e.x * inv_z * inv_z;
      precise float j11 = fy * inv_z, j12 = -fy * e.y * inv_z * inv_z;
      precise float r2 = r * r;
      precise float a = r2 * (j00 * j00 + j02 * j02) + float(HS_COV2D_DILATION);
      precise float b = r2 * (j02 * j12);
      precise float c = r2 * (j11 * j11 + j12 * j12) + float(HS_COV2D_DILATION);
      precise float det = a * c - b * b;
      if (det > 0.0 && finite(u) && finite(v)) {
        const float inv_det = 1.0 / det;
        // Box of the 3-sigma ellipse, |dx| <= 3 sqrt(a); the margin only guards rounding.
        precise float ext_x = float(HS_SIGMA_EXTENT) * sqrt(a) * 1.0001 + 1e-3;
        precise float ext_y = float(HS_SIGMA_EXTENT) * sqrt(c) * 1.0001 + 1e-3;
        const float fx0 = max(0.0, ceil(u - ext_x)), fx1 = min(float(width) - 1.0, floor(u + ext_x));
        const float fy0 = max(0.0, ceil(v - ext_y)), fy1 = min(float(height) - 1.0, floor(v + ext_y));
        if (fx0 <= fx1 && fy0 <= fy1) {
          const int x0 = int(fx0), x1 = int(fx1), y0 = int(fy0), y1 = int(fy1);
          mean2d[2 * i] = u;
          mean2d[2 * i + 1] = v;
          cov2d[3 * i] = a;
          cov2d[3 * i + 1] = b;
          cov2d[3 * i + 2] = c;
          conic[3 * i] = c * inv_det;
          conic[3 * i + 1] = -b * inv_det;
          conic[3 * i + 2] = a * inv_det;
          opacity[i] = 1.0 / (1.0 + exp(-opacity_logits[i]));
          pixel_box[4 * i] = x0;
          pixel_box[4 * i + 1] = y0;
          pixel_box[4 * i + 2] = x1;
          pixel_box[4 * i + 3] = y1;
          const uint wide = uint(x1 / HS_TILE_SIZE - x0 / HS_TILE_SIZE + 1);
          const uint high = uint(y1 / HS_TILE_SIZE - y0 / HS_TILE_SIZE + 1);
          tiles_touched[i] = wide * high;
          atomicAdd(s_visible, 1u);
        }
      }
    }
  }
  barrier();
  if (gl_LocalInvocationID.x == 0u && s_visible != 0u) atomicAdd(counters[0], s_visible);
}
