// Stage 1: project + cull. Each Gaussian's mean goes to the camera, then to the image; its
// isotropic covariance r^2 I goes through the EWA approximation J (r^2 I) J^T (the rotation
// drops out for isotropic Gaussians) plus a dilation of 0.3 px^2, with J taken at the mean
// clamped to a guard band around the view (ewa_point in pipeline.h).
#include <algorithm>
#include <cmath>

#include "raster/cpu/pipeline.h"

namespace hierslam::cpu {

template <typename S>
void project_gaussians(const GaussianView<S>& g, const CameraParams<S>& cam, Projected<S>& out,
                       int threads) {
  const size_t N = g.count;
  // resize, not assign: buffers reused across frames are not cleared again. Only the entries of
  // visible Gaussians (tiles_touched > 0) are read downstream, and those are all written here.
  out.p_cam.resize(3 * N);
  out.mean2d.resize(2 * N);
  out.cov2d.resize(3 * N);
  out.conic.resize(3 * N);
  out.opacity.resize(N);
  out.pixel_box.resize(4 * N);
  out.tiles_touched.resize(N);
  const S* R = cam.R;
  const S W = S(cam.width), H = S(cam.height);
  size_t visible = 0;

#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : visible)
  for (long long ii = 0; ii < static_cast<long long>(N); ++ii) {
    const size_t i = static_cast<size_t>(ii);
    out.tiles_touched[i] = 0;
    const S* m = g.means + 3 * i;
    const S x = R[0] * m[0] + R[1] * m[1] + R[2] * m[2] + cam.t[0];
    const S y = R[3] * m[0] + R[4] * m[1] + R[5] * m[2] + cam.t[1];
    const S z = R[6] * m[0] + R[7] * m[1] + R[8] * m[2] + cam.t[2];
    out.p_cam[3 * i + 0] = x;
    out.p_cam[3 * i + 1] = y;
    out.p_cam[3 * i + 2] = z;
    // The near plane also rejects NaN (every comparison with NaN is false).
    if (!(z >= cam.near_plane)) continue;

    const S r = std::exp(g.log_radii[i]);
    const S inv_z = S(1) / z;
    const S u = cam.fx * x * inv_z + cam.cx;
    const S v = cam.fy * y * inv_z + cam.cy;
    // J = [[fx/z, 0, -fx x_j/z^2], [0, fy/z, -fy y_j/z^2]] at the guard-band-clamped point
    // (ewa_point); Sigma2D = r^2 J J^T + dilation I.
    const EwaPoint<S> e = ewa_point(cam, x, y, z);
    const S j00 = cam.fx * inv_z, j02 = -cam.fx * e.x * inv_z * inv_z;
    const S j11 = cam.fy * inv_z, j12 = -cam.fy * e.y * inv_z * inv_z;
    const S r2 = r * r;
    const S a = r2 * (j00 * j00 + j02 * j02) + S(HS_COV2D_DILATION);
    const S b = r2 * (j02 * j12);
    const S c = r2 * (j11 * j11 + j12 * j12) + S(HS_COV2D_DILATION);
    const S det = a * c - b * b;
    if (!(det > S(0)) || !std::isfinite(u) || !std::isfinite(v)) continue;
    const S inv_det = S(1) / det;

    // Exact axis-aligned box of the 3-sigma ellipse: |dx| <= 3 sqrt(a). The small margin only
    // guards rounding; the per-pixel power test decides, so the image does not depend on tiles.
    const S ext_x = S(HS_SIGMA_EXTENT) * std::sqrt(a) * S(1.0001) + S(1e-3);
    const S ext_y = S(HS_SIGMA_EXTENT) * std::sqrt(c) * S(1.0001) + S(1e-3);
    const S fx0 = std::max(S(0), std::ceil(u - ext_x)), fx1 = std::min(W - 1, std::floor(u + ext_x));
    const S fy0 = std::max(S(0), std::ceil(v - ext_y)), fy1 = std::min(H - 1, std::floor(v + ext_y));
    if (!(fx0 <= fx1) || !(fy0 <= fy1)) continue;  // off screen

    const int x0 = int(fx0), x1 = int(fx1), y0 = int(fy0), y1 = int(fy1);
    out.mean2d[2 * i + 0] = u;
    out.mean2d[2 * i + 1] = v;
    out.cov2d[3 * i + 0] = a;
    out.cov2d[3 * i + 1] = b;
    out.cov2d[3 * i + 2] = c;
    out.conic[3 * i + 0] = c * inv_det;
    out.conic[3 * i + 1] = -b * inv_det;
    out.conic[3 * i + 2] = a * inv_det;
    out.opacity[i] = S(1) / (S(1) + std::exp(-g.opacity_logits[i]));
    int32_t* box = &out.pixel_box[4 * i];
    box[0] = x0, box[1] = y0, box[2] = x1, box[3] = y1;
    const uint32_t tiles_wide = uint32_t(x1 / HS_TILE_SIZE - x0 / HS_TILE_SIZE + 1);
    const uint32_t tiles_high = uint32_t(y1 / HS_TILE_SIZE - y0 / HS_TILE_SIZE + 1);
    out.tiles_touched[i] = tiles_wide * tiles_high;
    ++visible;
  }
  out.visible = visible;
}

template void project_gaussians<float>(const GaussianView<float>&, const CameraParams<float>&,
                                       Projected<float>&, int);
template void project_gaussians<double>(const GaussianView<double>&, const CameraParams<double>&,
                                        Projected<double>&, int);

}  // namespace hierslam::cpu
