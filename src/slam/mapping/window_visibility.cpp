// The conservative visibility test of a mapping window (window_visibility.h).
#include "slam/mapping/window_visibility.h"

#include <cmath>

#include "raster/raster_constants.h"

namespace hierslam::slam {
namespace {

// Pixels added to every box: the rasterizers' float rounding, and the last pixel row.
constexpr double kMarginPx = 2.0;

// Whether a Gaussian at camera-frame point (x, y, z) with radius r may touch the image of
// `k`. The rasterizers' 2-D covariance is r^2 J J^T + dilation I with J the EWA Jacobian at
// the guard-band-clamped point (|x/z| clamped, never grown), so its x variance is at most
// r^2 (fx/z)^2 (1 + (x/z)^2) + dilation, and the 3-sigma half-width at most
// 3 (r fx/z sqrt(1 + (x/z)^2) + sqrt(dilation)); likewise in y.
bool may_touch(const Intrinsics& k, double x, double y, double z, double r) {
  if (!(z > 0)) return false;  // behind the camera, or NaN: culled by the near plane
  const double tx = x / z, ty = y / z;
  const double u = k.fx * tx + k.cx, v = k.fy * ty + k.cy;
  const double dilation = std::sqrt(double(HS_COV2D_DILATION));
  const double ext_x = HS_SIGMA_EXTENT * 1.001 * (r * k.fx / z * std::sqrt(1 + tx * tx) + dilation) + kMarginPx;
  const double ext_y = HS_SIGMA_EXTENT * 1.001 * (r * k.fy / z * std::sqrt(1 + ty * ty) + dilation) + kMarginPx;
  // Not written as a negation of "outside": a NaN or infinite bound keeps the Gaussian.
  return !(u + ext_x < 0 || u - ext_x > k.width - 1 || v + ext_y < 0 || v - ext_y > k.height - 1);
}

}  // namespace

std::vector<unsigned char> seen_by_window(const GaussianMap& map, const std::vector<WindowView>& window) {
  const size_t N = map.size();
  std::vector<unsigned char> seen(N, 0);
  const float* means = map.means();
  const float* log_radii = map.log_radii();
  for (const WindowView& view : window) {
    const Mat4& T = view.camera.world_to_camera;
    const Intrinsics& k = view.camera.intrinsics;
#pragma omp parallel for schedule(static)
    for (long long ii = 0; ii < static_cast<long long>(N); ++ii) {
      const size_t i = static_cast<size_t>(ii);
      if (seen[i]) continue;
      const double mx = means[3 * i], my = means[3 * i + 1], mz = means[3 * i + 2];
      const double x = T(0, 0) * mx + T(0, 1) * my + T(0, 2) * mz + T(0, 3);
      const double y = T(1, 0) * mx + T(1, 1) * my + T(1, 2) * mz + T(1, 3);
      const double z = T(2, 0) * mx + T(2, 1) * my + T(2, 2) * mz + T(2, 3);
      seen[i] = may_touch(k, x, y, z, std::exp(double(log_radii[i])));
    }
  }
  return seen;
}

}  // namespace hierslam::slam
