#version 450
// The colour gradient of the mapping loss with SSIM (train/vulkan/mapping_loss.h), after
// mapping_loss_forward.comp left the coefficients a = dS/dmu_x, b = dS/dm_xx, c = dS/dm_xy of
// every pixel and channel in `coef` (planar, coef[(3 ch + k) W H + p]).
//
// The adjoint, as src/losses/ssim_loss.cpp derives it: the statistics are u = G v with G the
// separable 11-tap window, "same" size, zero padding; G is symmetric, so its vector-Jacobian
// product is G^T = G itself (the same row and column passes, on the coefficient maps); and the
// pixel-wise products give d(x x)/dx = 2 x, d(x y)/dx = y. With g = dL/dS = 1 / (3 W H):
//   d(mean SSIM)/dx = g (G a + 2 x G b + y G c),
// and the colour term w_color ((1 - s) L1 + s (1 - mean SSIM)) has the gradient
//   grad_color = l1_grad sign(x - y) - ssim_grad (G a + 2 x G b + y G c),
// l1_grad = w_color (1 - s) / (3 W H), ssim_grad = w_color s / (3 W H) (sign 0 where x == y).
//
// One 16 x 16 workgroup per tile, one invocation per pixel; per channel the 26 x 26 apron of
// a, b, c (0 outside the image) in shared memory, a row pass to 26 x 16 outputs each, a column
// pass per pixel. Constant, short loops (3 channels, 3 loads, 2 row outputs per invocation).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "mapping_loss.glsl"

layout(local_size_x = 16, local_size_y = 16) in;

layout(std430, binding = 0) readonly buffer Color { float color[]; };           // W H 3
layout(std430, binding = 1) readonly buffer ObsColor { float obs_color[]; };    // W H 3
layout(std430, binding = 2) readonly buffer Coef { float coef[]; };             // 9 W H
layout(std430, binding = 3) writeonly buffer GradColor { float grad_color[]; }; // W H 3

layout(push_constant) uniform Push {
  uint width, height;
  float l1_grad;    // w_color (1 - s) / (3 W H)
  float ssim_grad;  // w_color s / (3 W H)
  float window[HS_ML_TAPS];
} pc;

shared float sh_c[3u * HS_ML_APRON];  // a, b, c over the apron
shared float sh_h[3u * HS_ML_ROWS];   // their row pass

void main() {
  const uint W = pc.width, H = pc.height;
  const uint lx = gl_LocalInvocationID.x, ly = gl_LocalInvocationID.y;
  const uint li = gl_LocalInvocationIndex;
  const uint px = gl_WorkGroupID.x * HS_ML_TILE + lx, py = gl_WorkGroupID.y * HS_ML_TILE + ly;
  const bool inside = px < W && py < H;
  const uint p = py * W + px;
  const uint n = W * H;
  const int ox = int(gl_WorkGroupID.x * HS_ML_TILE) - HS_ML_RADIUS;
  const int oy = int(gl_WorkGroupID.y * HS_ML_TILE) - HS_ML_RADIUS;

  for (uint ch = 0u; ch < 3u; ++ch) {
    for (uint t = li; t < HS_ML_APRON; t += HS_ML_INVOCATIONS) {
      const int gx = ox + int(t % HS_ML_SPAN), gy = oy + int(t / HS_ML_SPAN);
      float a = 0.0, b = 0.0, c = 0.0;
      if (gx >= 0 && gy >= 0 && gx < int(W) && gy < int(H)) {
        const uint q = uint(gy) * W + uint(gx);
        a = coef[(3u * ch) * n + q];
        b = coef[(3u * ch + 1u) * n + q];
        c = coef[(3u * ch + 2u) * n + q];
      }
      sh_c[t] = a;
      sh_c[HS_ML_APRON + t] = b;
      sh_c[2u * HS_ML_APRON + t] = c;
    }
    barrier();
    for (uint o = li; o < HS_ML_ROWS; o += HS_ML_INVOCATIONS) {
      const uint base = (o / HS_ML_TILE) * HS_ML_SPAN + (o % HS_ML_TILE);
      float ha = 0.0, hb = 0.0, hc = 0.0;
      [[unroll]] for (uint i = 0u; i < HS_ML_TAPS; ++i) {
        const float g = pc.window[i];
        ha += g * sh_c[base + i];
        hb += g * sh_c[HS_ML_APRON + base + i];
        hc += g * sh_c[2u * HS_ML_APRON + base + i];
      }
      sh_h[o] = ha;
      sh_h[HS_ML_ROWS + o] = hb;
      sh_h[2u * HS_ML_ROWS + o] = hc;
    }
    barrier();
    if (inside) {
      float Ga = 0.0, Gb = 0.0, Gc = 0.0;
      [[unroll]] for (uint j = 0u; j < HS_ML_TAPS; ++j) {
        const uint q = (ly + j) * HS_ML_TILE + lx;
        const float g = pc.window[j];
        Ga += g * sh_h[q];
        Gb += g * sh_h[HS_ML_ROWS + q];
        Gc += g * sh_h[2u * HS_ML_ROWS + q];
      }
      const float x = color[3u * p + ch], y = obs_color[3u * p + ch];
      const float dssim = Ga + 2.0 * x * Gb + y * Gc;
      grad_color[3u * p + ch] = pc.l1_grad * hs_ml_sign(x, y) - pc.ssim_grad * dssim;
    }
    barrier();  // the next channel overwrites sh_c and sh_h
  }
}
