#version 450
// The forward half of the mapping loss (train/vulkan/mapping_loss.h; the CPU's
// depth_l1_loss, l1_loss and mean_ssim of src/losses/, combined as src/slam/mapping/
// optimize_map.cpp does). One 16 x 16 workgroup per tile of pixels, one invocation per pixel:
//
// - depth L1: |d - d_obs| over the pixels with a valid observation (d_obs > 0 and finite), and
//   its gradient grad_depth = depth_grad * sign(d - d_obs) (depth_grad = w_depth / valid
//   pixels, 0 where there are none), 0 at invalid pixels and where d == d_obs;
// - colour L1: |c - c_obs| over the three channels; without SSIM its gradient is written here,
//   grad_color = color_grad * sign(c - c_obs) (color_grad = w_color (1 - s) / (3 W H)); with
//   SSIM mapping_loss_backward.comp writes grad_color;
// - SSIM (when pc.ssim != 0), per channel, exactly as src/losses/ssim_loss.cpp: the five
//   statistics mu_x = G x, mu_y = G y, m_xx = G(x x), m_yy = G(y y), m_xy = G(x y) with G the
//   separable 11-tap window applied "same"-size with zero padding (a row pass over the tile's
//   26 x 26 apron into shared memory, 26 x 16 outputs per statistic, then a column pass per
//   pixel; taps added in the CPU's order), then
//     A1 = 2 mu_x mu_y + C1, A2 = 2 (m_xy - mu_x mu_y) + C2,
//     B1 = mu_x^2 + mu_y^2 + C1, B2 = (m_xx - mu_x^2) + (m_yy - mu_y^2) + C2,
//     S = A1 A2 / (B1 B2),
//   and the three coefficients of S's adjoint (the derivation in ssim_loss.cpp), without the
//   factor dL/dS = 1 / (3 W H) that the backward shader applies:
//     a = dS/dmu_x = 2 mu_y (A2 - A1) / (B1 B2) + 2 mu_x S (1/B2 - 1/B1),
//     b = dS/dm_xx = -S / B2,   c = dS/dm_xy = 2 A1 / (B1 B2),
//   stored planar, coef[(3 ch + k) W H + p] for k = a, b, c.
//
// Per workgroup, the sums over its pixels of the depth L1, the colour L1 and (1 - S) over the
// channels (accumulating the dissimilarity keeps the sum small where the render matches) go
// to partials[3 group + 0, 1, 2], summed in shared memory in a fixed order (16 invocations
// each add 16 consecutive values, then one adds those 16; no atomics, two barriers where a
// tree of halves takes eight). mapping_loss_reduce.comp adds the workgroups' partials. The
// loop trip counts are small and constant (3 channels, 3 apron loads and 2 row outputs per
// invocation, the sums unrolled): far from lavapipe's 65535-iteration limit at any size.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"
#include "mapping_loss.glsl"

layout(local_size_x = 16, local_size_y = 16) in;

layout(std430, binding = 0) readonly buffer Color { float color[]; };           // W H 3
layout(std430, binding = 1) readonly buffer Depth { float depth[]; };           // W H
layout(std430, binding = 2) readonly buffer ObsColor { float obs_color[]; };    // W H 3
layout(std430, binding = 3) readonly buffer ObsDepth { float obs_depth[]; };    // W H
layout(std430, binding = 4) writeonly buffer GradColor { float grad_color[]; }; // W H 3
layout(std430, binding = 5) writeonly buffer GradDepth { float grad_depth[]; }; // W H
layout(std430, binding = 6) writeonly buffer Coef { float coef[]; };            // 9 W H
layout(std430, binding = 7) writeonly buffer Partials { float partials[]; };    // 3 per group

layout(push_constant) uniform Push {
  uint width, height;
  uint ssim;          // 1: compute SSIM (coefficients and its partial sums)
  float depth_grad;   // w_depth / valid depth pixels (0 when none)
  float color_grad;   // w_color (1 - s) / (3 W H): the L1 gradient, written here without SSIM
  float window[HS_ML_TAPS];
} pc;

shared float sh_x[HS_ML_APRON];
shared float sh_y[HS_ML_APRON];
// The row pass's five statistics (26 x 16 each); afterwards the three partial sums.
shared float sh_h[5u * HS_ML_ROWS];

void main() {
  const uint W = pc.width, H = pc.height;
  const uint lx = gl_LocalInvocationID.x, ly = gl_LocalInvocationID.y;
  const uint li = gl_LocalInvocationIndex;
  const uint px = gl_WorkGroupID.x * HS_ML_TILE + lx, py = gl_WorkGroupID.y * HS_ML_TILE + ly;
  const bool inside = px < W && py < H;
  const uint p = py * W + px;
  const uint n = W * H;

  float s_depth = 0.0, s_color = 0.0, s_dissim = 0.0;
  if (inside) {
    const float d = depth[p], o = obs_depth[p];
    float gd = 0.0;
    if (hs_ml_valid_depth(o)) {
      s_depth = abs(d - o);
      gd = pc.depth_grad * hs_ml_sign(d, o);
    }
    grad_depth[p] = gd;
    [[unroll]] for (uint ch = 0u; ch < 3u; ++ch) {
      const float x = color[3u * p + ch], y = obs_color[3u * p + ch];
      s_color += abs(x - y);
      if (pc.ssim == 0u) grad_color[3u * p + ch] = pc.color_grad * hs_ml_sign(x, y);
    }
  }

  if (pc.ssim != 0u) {  // uniform: every barrier below is reached by the whole workgroup
    const int ox = int(gl_WorkGroupID.x * HS_ML_TILE) - HS_ML_RADIUS;
    const int oy = int(gl_WorkGroupID.y * HS_ML_TILE) - HS_ML_RADIUS;
    for (uint ch = 0u; ch < 3u; ++ch) {
      // The apron of x and y, zero outside the image.
      for (uint t = li; t < HS_ML_APRON; t += HS_ML_INVOCATIONS) {
        const int gx = ox + int(t % HS_ML_SPAN), gy = oy + int(t / HS_ML_SPAN);
        float xv = 0.0, yv = 0.0;
        if (gx >= 0 && gy >= 0 && gx < int(W) && gy < int(H)) {
          const uint q = uint(gy) * W + uint(gx);
          xv = color[3u * q + ch];
          yv = obs_color[3u * q + ch];
        }
        sh_x[t] = xv;
        sh_y[t] = yv;
      }
      barrier();
      // Row pass: the 26 apron rows at the tile's 16 columns.
      for (uint o = li; o < HS_ML_ROWS; o += HS_ML_INVOCATIONS) {
        const uint base = (o / HS_ML_TILE) * HS_ML_SPAN + (o % HS_ML_TILE);
        float hx = 0.0, hy = 0.0, hxx = 0.0, hyy = 0.0, hxy = 0.0;
        [[unroll]] for (uint i = 0u; i < HS_ML_TAPS; ++i) {
          const float g = pc.window[i], xv = sh_x[base + i], yv = sh_y[base + i];
          hx += g * xv;
          hy += g * yv;
          hxx += g * (xv * xv);
          hyy += g * (yv * yv);
          hxy += g * (xv * yv);
        }
        sh_h[o] = hx;
        sh_h[HS_ML_ROWS + o] = hy;
        sh_h[2u * HS_ML_ROWS + o] = hxx;
        sh_h[3u * HS_ML_ROWS + o] = hyy;
        sh_h[4u * HS_ML_ROWS + o] = hxy;
      }
      barrier();
      // Column pass at this pixel, then S and its adjoint's coefficients.
      if (inside) {
        float mx = 0.0, my = 0.0, mxx = 0.0, myy = 0.0, mxy = 0.0;
        [[unroll]] for (uint j = 0u; j < HS_ML_TAPS; ++j) {
          const uint q = (ly + j) * HS_ML_TILE + lx;
          const float g = pc.window[j];
          mx += g * sh_h[q];
          my += g * sh_h[HS_ML_ROWS + q];
          mxx += g * sh_h[2u * HS_ML_ROWS + q];
          myy += g * sh_h[3u * HS_ML_ROWS + q];
          mxy += g * sh_h[4u * HS_ML_ROWS + q];
        }
        const float A1 = 2.0 * mx * my + HS_ML_C1;
        const float A2 = 2.0 * (mxy - mx * my) + HS_ML_C2;
        const float B1 = mx * mx + my * my + HS_ML_C1;
        const float B2 = (mxx - mx * mx) + (myy - my * my) + HS_ML_C2;
        const float D = B1 * B2;
        const float S = A1 * A2 / D;
        s_dissim += 1.0 - S;
        coef[(3u * ch) * n + p] = 2.0 * my * (A2 - A1) / D + 2.0 * mx * S * (1.0 / B2 - 1.0 / B1);
        coef[(3u * ch + 1u) * n + p] = -S / B2;
        coef[(3u * ch + 2u) * n + p] = 2.0 * A1 / D;
      }
      barrier();  // the next channel overwrites sh_x, sh_y and sh_h
    }
  }

  // The workgroup's three sums in a fixed order, two levels (two barriers: each costs a
  // switch of every invocation on lavapipe): 16 invocations each add 16 consecutive values,
  // then the first adds those 16 partials.
  sh_h[li] = s_depth;
  sh_h[HS_ML_INVOCATIONS + li] = s_color;
  sh_h[2u * HS_ML_INVOCATIONS + li] = s_dissim;
  barrier();
  if (li < 16u) {
    [[unroll]] for (uint k = 0u; k < 3u; ++k) {
      const uint base = k * HS_ML_INVOCATIONS + 16u * li;
      float sum = sh_h[base];
      [[unroll]] for (uint i = 1u; i < 16u; ++i) sum += sh_h[base + i];
      sh_h[base] = sum;
    }
  }
  barrier();
  if (li == 0u) {
    const uint group = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    [[unroll]] for (uint k = 0u; k < 3u; ++k) {
      const uint base = k * HS_ML_INVOCATIONS;
      float sum = sh_h[base];
      [[unroll]] for (uint i = 1u; i < 16u; ++i) sum += sh_h[base + 16u * i];
      partials[3u * group + k] = sum;
    }
  }
}
