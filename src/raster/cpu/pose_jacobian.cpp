// The forward-mode pose pass: per pixel, the derivatives of the rendered colour, depth and
// silhouette with respect to the twist xi of the left update T_cw <- exp(xi^) T_cw at xi = 0,
// after a forward pass on the same map and camera.
//
// Stage 1, per Gaussian: the tangents of what the blend reads, d(u, v, A, B, C, z)/dxi, from
// dp_c/dxi = [I | -[p_c]x] through the pinhole, the EWA covariance and the conic inverse
// (jvp.h). Opacity and colour do not depend on the pose.
//
// Stage 2, per tile, front to back over the depth-sorted list, with per pixel T and its
// tangent dT (T_0 = 1, dT_0 = 0): for a contributing Gaussian i,
//   dalpha_i = -alpha_i dpower_i            (0 where alpha is clamped at 0.99)
//   dw_i     = dalpha_i T_i + alpha_i dT_i  (w_i = alpha_i T_i)
//   dC += c_i dw_i, dS += dw_i, dD += z_i dw_i + w_i dz_i
//   dT_{i+1} = dT_i (1 - alpha_i) - T_i dalpha_i
// A Gaussian contributes exactly where the forward blended it: the footprint rule of splat.h
// and a list position below the pixel's last_index from the forward (which also encodes where
// the forward stopped before T dropped below 1e-4). In double the forward is the scalar blend
// of splat.h, so every decision is the same bit for bit; the float forward is the vectorized
// blend with its polynomial exp (|rel. error| < 4e-7), so a pair lying within rounding of the
// 1/255 alpha cut or the 3-sigma edge can be decided differently here: a change of the order
// of that pair's alpha (<= 0.011) in that pixel's derivatives, rare, and harmless to tracking.
#include <algorithm>
#include <cmath>
#include <vector>

#include "raster/cpu/jvp.h"
#include "raster/cpu/pipeline.h"
#include "raster/cpu/splat.h"

namespace hierslam::cpu {
namespace {

/// The 6 twist components padded to 8 lanes, so that the per-pair loops over them vectorize.
constexpr int L = 8;
/// Per Gaussian, 6 quantities (u, v, A, B, C, z) x L.
constexpr int kTangentU = 0, kTangentV = L, kTangentConic = 2 * L, kTangentZ = 5 * L,
              kTangentWidth = 6 * L;

template <typename S>
void gaussian_pose_tangents(const GaussianView<S>& g, const Projected<S>& proj,
                            const CameraParams<S>& cam, std::vector<S>& tangents, int threads) {
  const size_t N = g.count;
  tangents.resize(N * kTangentWidth);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (long long ii = 0; ii < static_cast<long long>(N); ++ii) {
    const size_t i = static_cast<size_t>(ii);
    if (!proj.tiles_touched[i]) continue;
    S* t = &tangents[i * kTangentWidth];
    std::fill(t, t + kTangentWidth, S(0));
    const S* p = &proj.p_cam[3 * i];
    S dp[3][6];
    jvp::left_twist(p, dp);
    jvp::pinhole(cam.fx, cam.fy, p, dp, t + kTangentU, t + kTangentV);
    const S r = std::exp(g.log_radii[i]);
    S dcov[3][6], dQ[3][6];
    jvp::ewa_cov2d(r * r, cam.fx, cam.fy, ewa_point(cam, p[0], p[1], p[2]), p, dp, dcov);
    jvp::conic_from_cov2d(&proj.conic[3 * i], dcov, dQ);
    for (int q = 0; q < 3; ++q)
      for (int k = 0; k < 6; ++k) t[kTangentConic + L * q + k] = dQ[q][k];
    for (int k = 0; k < 6; ++k) t[kTangentZ + k] = dp[2][k];
  }
}

/// First multiple of `stride` that is >= x (x >= 0).
inline int next_multiple(int x, int stride) { return (x + stride - 1) / stride * stride; }

}  // namespace

// One function of ~90 lines on purpose: the reference that shaders/pose_jacobian.comp is read
// against (tile, pixel, key in the same order); the per-Gaussian tangents are
// gaussian_pose_tangents (shaders/pose_tangents.comp).
template <typename S>
void pose_jacobian(const GaussianView<S>& g, const Projected<S>& proj, const TileBins& bins,
                   const CameraParams<S>& cam, const Image<int32_t>& last_index, int stride,
                   Image<S>& jacobian, int threads, std::vector<S>* tangents_scratch) {
  std::vector<S> local;
  std::vector<S>& tangents = tangents_scratch ? *tangents_scratch : local;
  gaussian_pose_tangents(g, proj, cam, tangents, threads);

  constexpr int JW = kPoseJacobianWidth;
  const int W = cam.width, H = cam.height, tiles_x = cam.tiles_x();
  const int tiles = tiles_x * cam.tiles_y();
  stride = std::max(1, stride);
  jacobian = Image<S>(W, H, JW);

#pragma omp parallel num_threads(threads)
  {
    // Per pixel: T, its tangent dT (L lanes) and the 5 output channels' tangents (5 x L).
    constexpr int PW = kPoseJacobianChannels * L;
    std::vector<S> T(HS_TILE_PIXELS), dT(L * HS_TILE_PIXELS), J(size_t(PW) * HS_TILE_PIXELS);
    std::vector<int32_t> last(HS_TILE_PIXELS);

    // Each tile writes only its own pixels: any schedule gives the same image.
#pragma omp for schedule(dynamic, 8)
    for (int tile = 0; tile < tiles; ++tile) {
      const uint64_t begin = bins.tile_ranges[2 * tile], end = bins.tile_ranges[2 * tile + 1];
      if (begin == end) continue;
      const int tx0 = (tile % tiles_x) * HS_TILE_SIZE, ty0 = (tile / tiles_x) * HS_TILE_SIZE;
      const int tx1 = std::min(tx0 + HS_TILE_SIZE, W) - 1, ty1 = std::min(ty0 + HS_TILE_SIZE, H) - 1;
      std::fill(T.begin(), T.end(), S(1));
      std::fill(dT.begin(), dT.end(), S(0));
      std::fill(J.begin(), J.end(), S(0));
      std::fill(last.begin(), last.end(), 0);
      int32_t tile_last = 0;  // no pixel of the tile blends a key at or past this position
      for (int py = next_multiple(ty0, stride); py <= ty1; py += stride)
        for (int px = next_multiple(tx0, stride); px <= tx1; px += stride) {
          const int p = (py - ty0) * HS_TILE_SIZE + (px - tx0);
          last[p] = last_index.at(px, py);
          tile_last = std::max(tile_last, last[p]);
        }

      for (uint64_t k = begin; k < begin + uint64_t(tile_last); ++k) {
        const uint32_t gi = bins.slot_owner[bins.slots[k]];
        const int32_t* box = &proj.pixel_box[4 * gi];
        const int x0 = next_multiple(std::max(box[0], tx0), stride), x1 = std::min(box[2], tx1);
        const int y0 = next_multiple(std::max(box[1], ty0), stride), y1 = std::min(box[3], ty1);
        const Splat<S> s{proj.mean2d[2 * gi], proj.mean2d[2 * gi + 1], proj.conic[3 * gi],
                         proj.conic[3 * gi + 1], proj.conic[3 * gi + 2], proj.opacity[gi]};
        const S* c = g.colors + 3 * gi;
        const S z = proj.p_cam[3 * gi + 2];
        const S* tg = &tangents[size_t(gi) * kTangentWidth];
        const S* dz = tg + kTangentZ;
        const int32_t list_position = int32_t(k - begin);  // 0-based; contributes if < last

        for (int py = y0; py <= y1; py += stride)
          for (int px = x0; px <= x1; px += stride) {
            const int p = (py - ty0) * HS_TILE_SIZE + (px - tx0);
            if (list_position >= last[p]) continue;
            S dx, dy, G, alpha;
            bool clamped;
            if (!splat_at(s, S(px), S(py), dx, dy, G, alpha, clamped)) continue;
            // dalpha = -alpha dpower, or 0 when clamped
            S dalpha[L];
            jvp::footprint_power<L>(s.A, s.B, s.C, dx, dy, tg, dalpha);
            const S dalpha_dpower = clamped ? S(0) : -alpha;
            for (int q = 0; q < L; ++q) dalpha[q] *= dalpha_dpower;
            const S Ti = T[p], w = alpha * Ti;
            S* dTi = &dT[L * p];
            S* Jp = &J[size_t(PW) * p];
            for (int q = 0; q < L; ++q) {
              const S dw = dalpha[q] * Ti + alpha * dTi[q];
              Jp[0 * L + q] += c[0] * dw;
              Jp[1 * L + q] += c[1] * dw;
              Jp[2 * L + q] += c[2] * dw;
              Jp[3 * L + q] += z * dw + w * dz[q];
              Jp[4 * L + q] += dw;
              dTi[q] = dTi[q] * (S(1) - alpha) - Ti * dalpha[q];
            }
            T[p] = Ti * (S(1) - alpha);
          }
      }

      for (int py = next_multiple(ty0, stride); py <= ty1; py += stride)
        for (int px = next_multiple(tx0, stride); px <= tx1; px += stride) {
          const int p = (py - ty0) * HS_TILE_SIZE + (px - tx0);
          S* out = &jacobian.at(px, py, 0);
          for (int ch = 0; ch < kPoseJacobianChannels; ++ch)
            for (int k = 0; k < 6; ++k) out[6 * ch + k] = J[size_t(PW) * p + L * ch + k];
        }
    }
  }
}

template void pose_jacobian<float>(const GaussianView<float>&, const Projected<float>&,
                                   const TileBins&, const CameraParams<float>&,
                                   const Image<int32_t>&, int, Image<float>&, int,
                                   std::vector<float>*);
template void pose_jacobian<double>(const GaussianView<double>&, const Projected<double>&,
                                    const TileBins&, const CameraParams<double>&,
                                    const Image<int32_t>&, int, Image<double>&, int,
                                    std::vector<double>*);

}  // namespace hierslam::cpu
