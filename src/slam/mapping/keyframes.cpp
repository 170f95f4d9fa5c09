#include "slam/mapping/keyframes.h"

#include <algorithm>
#include <cmath>

#include "slam/random.h"

namespace hierslam::slam {

Keyframe Keyframe::from_frame(const Frame& frame, const Mat4& world_to_camera, bool keep_labels) {
  Keyframe k;
  k.index = frame.index;
  k.world_to_camera = world_to_camera;
  k.intrinsics = frame.intrinsics;
  k.color.resize(frame.color.data.size());
  for (size_t i = 0; i < frame.color.data.size(); ++i)
    k.color[i] = uint8_t(std::lround(std::clamp(frame.color.data[i], 0.f, 1.f) * 255.f));
  k.depth = frame.depth.data;
  if (keep_labels) k.labels = frame.labels.data;
  return k;
}

ImageI32 Keyframe::label_image() const {
  if (labels.empty()) return {};
  ImageI32 im(intrinsics.width, intrinsics.height, 1);
  im.data = labels;
  return im;
}

ImageF Keyframe::color_image() const {
  ImageF im(intrinsics.width, intrinsics.height, 3);
  for (size_t i = 0; i < color.size(); ++i) im.data[i] = color[i] / 255.f;
  return im;
}

ImageF Keyframe::depth_image() const {
  ImageF im(intrinsics.width, intrinsics.height, 1);
  im.data = depth;
  return im;
}

std::vector<size_t> overlapping_keyframes(const std::vector<KeyframePose>& keyframes,
                                          const Frame& frame, const Mat4& world_to_camera,
                                          int samples, int border, uint64_t seed) {
  // Sample valid pixels (with replacement, as the reference).
  std::vector<size_t> valid;
  for (size_t p = 0; p < frame.depth.data.size(); ++p)
    if (frame.depth.data[p] > 0.f) valid.push_back(p);
  if (valid.empty() || keyframes.empty()) return {};
  Random rng(seed, uint64_t(frame.index), Random::kWindowPixels);
  const Intrinsics& K = frame.intrinsics;
  const Mat4 c2w = se3_inverse(world_to_camera);
  std::vector<Eigen::Vector3d> points(samples);
  for (int s = 0; s < samples; ++s) {
    const size_t p = valid[rng.below(valid.size())];
    const int u = int(p % K.width), v = int(p / K.width);
    const double z = frame.depth.data[p];
    const Eigen::Vector4d pc((u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z, 1.0);
    points[s] = (c2w * pc).head<3>();
  }
  std::vector<std::pair<double, size_t>> overlap;
  for (size_t k = 0; k < keyframes.size(); ++k) {
    const KeyframePose& kf = keyframes[k];
    const Eigen::Matrix3d R = kf.world_to_camera.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = kf.world_to_camera.topRightCorner<3, 1>();
    const Intrinsics& KK = kf.intrinsics;
    int inside = 0;
    for (const auto& pw : points) {
      const Eigen::Vector3d pc = R * pw + t;
      if (pc.z() <= 0) continue;
      const double u = KK.fx * pc.x() / pc.z() + KK.cx, v = KK.fy * pc.y() / pc.z() + KK.cy;
      if (u >= border && u < KK.width - border && v >= border && v < KK.height - border) ++inside;
    }
    if (inside > 0) overlap.push_back({double(inside) / samples, k});
  }
  // Most overlapping first; ties by keyframe order (stable).
  std::stable_sort(overlap.begin(), overlap.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<size_t> out;
  for (const auto& [_, k] : overlap) out.push_back(k);
  return out;
}

}  // namespace hierslam::slam
