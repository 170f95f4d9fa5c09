// Dense RGB-D alignment of a frame to a render (render_alignment.h): the target pyramid, the
// residuals with their Jacobians, and the coarse-to-fine Gauss-Newton loop.
#include "slam/tracking/render_alignment.h"

#include <cmath>

#include <Eigen/Cholesky>

#include <hierslam/error.h>
#include <hierslam/interrupt.h>

#include "slam/tracking/frame_pyramid.h"

namespace hierslam::tracking {
namespace {

/// A target pixel whose depth differs from a 4-neighbour's by more than this fraction of its
/// own lies on a depth edge: its depth gradient says nothing about the surface, so it is left
/// out of every correspondence.
constexpr float kDepthEdge = 0.1f;
/// Huber thresholds of the unweighted residuals: 1 cm of depth, 0.05 of intensity.
constexpr double kHuberDepth = 0.01, kHuberIntensity = 0.05;
/// A level with fewer correspondences than this is not solved (6 unknowns, noisy pixels).
constexpr size_t kMinCorrespondences = 60;
/// Gauss-Newton stops on a level once the step's norm (metres and radians) is below this.
constexpr double kConvergedStep = 1e-6;

float intensity_of(const ImageF& color, int x, int y) {
  const float* c = &color.at(x, y, 0);
  return (c[0] + c[1] + c[2]) * (1.f / 3.f);
}

AlignmentTarget target_level(const Frame& level) {
  const int w = level.depth.width, h = level.depth.height;
  AlignmentTarget t;
  t.intrinsics = level.intrinsics;
  t.intensity = ImageF(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) t.intensity.at(x, y) = intensity_of(level.color, x, y);
  t.depth = level.depth;
  t.usable = ImageF(w, h, 1, 0.f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float d = t.depth.at(x, y);
      if (!(d > 0.f)) continue;
      bool edge = false;
      const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
      for (int n = 0; n < 4; ++n) {
        if (nx[n] < 0 || ny[n] < 0 || nx[n] >= w || ny[n] >= h) continue;
        const float e = t.depth.at(nx[n], ny[n]);
        edge = edge || !(e > 0.f) || std::abs(e - d) > kDepthEdge * d;
      }
      t.usable.at(x, y) = edge ? 0.f : 1.f;
    }
  return t;
}

/// Bilinear interpolation of `image` at (x0 + ax, y0 + ay) and its exact derivatives along x
/// and y there (the interpolant's, so that the Jacobian is that of the residual minimised);
/// the caller has checked the four pixels.
struct Sample {
  double value, dx, dy;
};
Sample bilinear(const ImageF& image, int x0, int y0, double ax, double ay) {
  const double a = image.at(x0, y0), b = image.at(x0 + 1, y0);
  const double c = image.at(x0, y0 + 1), d = image.at(x0 + 1, y0 + 1);
  const double top = a + ax * (b - a), bottom = c + ax * (d - c);
  return {top + ay * (bottom - top), (1 - ay) * (b - a) + ay * (d - c), bottom - top};
}

/// The Jacobian of a residual r(pi(p)) - c p_z with respect to the left twist of M at p = M X:
/// with a = dr/dp (1x3), dp/dxi = [I | -p^], so dr/drho = a and dr/dphi = -a p^ = p x a.
Eigen::Matrix<double, 1, 6> twist_row(const Eigen::Vector3d& a, const Eigen::Vector3d& p) {
  Eigen::Matrix<double, 1, 6> row;
  row.head<3>() = a.transpose();
  row.tail<3>() = p.cross(a).transpose();
  return row;
}

/// Normal equations of one image row (summed in a fixed order afterwards: deterministic).
struct RowSums {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Vec6 g = Vec6::Zero();
  double cost = 0;
  size_t count = 0;
};

/// Huber: IRLS weight of residual r with threshold k, and its cost.
double huber_weight(double r, double k) { return std::abs(r) <= k ? 1.0 : k / std::abs(r); }
double huber_cost(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 0.5 * r * r : k * (a - 0.5 * k);
}

}  // namespace

std::vector<AlignmentTarget> alignment_targets(const RenderResult& render, const Intrinsics& intrinsics,
                                               const AlignmentSettings& settings) {
  const int W = render.depth.width, H = render.depth.height;
  if (intrinsics.width != W || intrinsics.height != H)
    throw Error("alignment_targets: the render is " + std::to_string(W) + "x" + std::to_string(H) +
                ", the intrinsics " + std::to_string(intrinsics.width) + "x" +
                std::to_string(intrinsics.height));
  // The render as a frame: depth normalised by the silhouette where the map explains the pixel
  // (the blended depth is not normalised), none elsewhere.
  Frame rendered;
  rendered.intrinsics = intrinsics;
  rendered.color = render.color;
  rendered.depth = ImageF(W, H, 1, 0.f);
  const float threshold = float(settings.silhouette_threshold);
  for (size_t p = 0; p < render.depth.pixels(); ++p) {
    const float s = render.silhouette.data[p];
    if (s > threshold && s > 0.f) rendered.depth.data[p] = render.depth.data[p] / s;
  }
  std::vector<AlignmentTarget> targets;
  for (const Frame& level : frame_pyramid(rendered, std::max(0, settings.levels - 1)))
    targets.push_back(target_level(level));
  return targets;
}

bool alignment_residual(const AlignmentTarget& t, const Frame& source, int x, int y, const Mat4& M,
                        double max_depth_diff, Eigen::Vector2d* residual,
                        Eigen::Matrix<double, 2, 6>* jacobian) {
  const float d = source.depth.at(x, y);
  if (!(d > 0.f) || !std::isfinite(d)) return false;
  const Intrinsics& ks = source.intrinsics;
  const Eigen::Vector3d X((x - ks.cx) / ks.fx * d, (y - ks.cy) / ks.fy * d, d);
  const Eigen::Vector3d p = M.topLeftCorner<3, 3>() * X + M.topRightCorner<3, 1>();
  if (!(p.z() > 1e-6)) return false;
  const Intrinsics& k = t.intrinsics;
  const double u = k.fx * p.x() / p.z() + k.cx, v = k.fy * p.y() / p.z() + k.cy;
  const int x0 = int(std::floor(u)), y0 = int(std::floor(v));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= t.depth.width || y0 + 1 >= t.depth.height) return false;
  if (!(t.usable.at(x0, y0) > 0 && t.usable.at(x0 + 1, y0) > 0 && t.usable.at(x0, y0 + 1) > 0 &&
        t.usable.at(x0 + 1, y0 + 1) > 0))
    return false;
  const double ax = u - x0, ay = v - y0;
  const Sample depth = bilinear(t.depth, x0, y0, ax, ay);
  const double r_depth = depth.value - p.z();
  if (std::abs(r_depth) > max_depth_diff) return false;
  const Sample intensity = bilinear(t.intensity, x0, y0, ax, ay);
  const double r_intensity = intensity.value - intensity_of(source.color, x, y);
  if (residual) *residual << r_depth, r_intensity;
  if (jacobian) {
    // d(pi)/dp = [[fx/z, 0, -fx x/z^2], [0, fy/z, -fy y/z^2]]; a sample's image-space
    // derivative (gx, gy) through it gives d(sample)/dp.
    const double iz = 1.0 / p.z();
    const auto through_projection = [&](const Sample& s) {
      return Eigen::Vector3d(s.dx * k.fx * iz, s.dy * k.fy * iz,
                             -(s.dx * k.fx * p.x() + s.dy * k.fy * p.y()) * iz * iz);
    };
    jacobian->row(0) = twist_row(through_projection(depth) - Eigen::Vector3d::UnitZ(), p);  // - p_z
    jacobian->row(1) = twist_row(through_projection(intensity), p);
  }
  return true;
}

AlignmentResult align_to_targets(const std::vector<AlignmentTarget>& targets, const Frame& frame,
                                 const AlignmentSettings& settings) {
  const std::vector<Frame> sources = frame_pyramid(frame, int(targets.size()) - 1);
  AlignmentResult result;
  Mat4 M = Mat4::Identity();
  const double wd = settings.depth_weight, wc = settings.color_weight;
  for (int level = int(targets.size()) - 1; level >= 0; --level) {
    const AlignmentTarget& target = targets[size_t(level)];
    const Frame& source = sources[size_t(level)];
    if (source.depth.width != target.depth.width || source.depth.height != target.depth.height)
      throw Error("align_to_targets: frame " + std::to_string(frame.index) + " level " +
                  std::to_string(level) + " differs in size from the render's");
    // The gate widens at coarse levels, where one pixel spans more depth.
    const double gate = settings.max_depth_diff * double(1 << level);
    for (int it = 0; it < settings.iterations; ++it) {
      throw_if_interrupted();
      const int h = source.depth.height, w = source.depth.width;
      std::vector<RowSums> rows(static_cast<size_t>(h));
#pragma omp parallel for schedule(static)
      for (int y = 0; y < h; ++y) {
        RowSums& s = rows[size_t(y)];
        Eigen::Vector2d r;
        Eigen::Matrix<double, 2, 6> J;
        for (int x = 0; x < w; ++x) {
          if (!alignment_residual(target, source, x, y, M, gate, &r, &J)) continue;
          const double rd = wd * r[0], ri = wc * r[1];
          const double hd = huber_weight(rd, wd * kHuberDepth), hi = huber_weight(ri, wc * kHuberIntensity);
          const Eigen::Matrix<double, 1, 6> jd = wd * J.row(0), ji = wc * J.row(1);
          // Gauss-Newton with IRLS weights: H += w J^T J, g += w J^T r per residual; H's upper
          // triangle only (21 of its 36 entries: the full outer products were a third of the
          // alignment's time), mirrored once per iteration.
          for (int a = 0; a < 6; ++a) {
            const double da = hd * jd[a], ia = hi * ji[a];
            for (int b = a; b < 6; ++b) s.H(a, b) += da * jd[b] + ia * ji[b];
          }
          s.g.noalias() += hd * rd * jd.transpose() + hi * ri * ji.transpose();
          s.cost += huber_cost(rd, wd * kHuberDepth) + huber_cost(ri, wc * kHuberIntensity);
          ++s.count;
        }
      }
      RowSums total;
      for (const RowSums& s : rows) {
        total.H += s.H, total.g += s.g, total.cost += s.cost, total.count += s.count;
      }
      total.H.triangularView<Eigen::StrictlyLower>() = total.H.transpose();
      result.correspondences = total.count;
      result.cost = total.count ? total.cost / double(total.count) : 0.0;
      if (total.count < kMinCorrespondences) break;
      // A touch of Levenberg damping keeps a nearly singular H (a plane seen head-on leaves
      // in-plane motion to the intensity term alone) from taking a wild step.
      Eigen::Matrix<double, 6, 6> A = total.H;
      A.diagonal() *= 1.0 + 1e-4;
      const Vec6 step = A.ldlt().solve(-total.g);
      if (!step.allFinite()) break;
      M = se3_orthonormalize(se3_left_update(step, M));
      ++result.iterations;
      if (step.norm() < kConvergedStep) break;
    }
  }
  result.motion = M;
  return result;
}

}  // namespace hierslam::tracking
