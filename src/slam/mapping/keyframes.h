#pragma once
// Keyframes kept for mapping, compact: 8-bit colour and float depth (7 bytes a pixel), and the
// pose estimated when they were added.
#include <cstdint>
#include <vector>

#include <hierslam/dataset.h>

namespace hierslam::slam {

/// What of a keyframe the overlap test needs; kept in memory for every keyframe, also when its
/// pixels are spilled (keyframe_store.h).
struct KeyframePose {
  int index = 0;
  Mat4 world_to_camera = Mat4::Identity();
  Intrinsics intrinsics;
};

struct Keyframe {
  int index = 0;
  Mat4 world_to_camera = Mat4::Identity();
  Intrinsics intrinsics;
  std::vector<uint8_t> color;  // W x H x 3
  std::vector<float> depth;    // W x H
  std::vector<int32_t> labels; // W x H class ids, empty without semantics

  static Keyframe from_frame(const Frame& frame, const Mat4& world_to_camera, bool keep_labels);
  /// The colour and depth as images (colour / 255).
  ImageF color_image() const;
  ImageF depth_image() const;
  ImageI32 label_image() const;
  KeyframePose pose() const { return {index, world_to_camera, intrinsics}; }
  /// The pixel bytes (colour, depth, labels): what the keyframe memory budget counts.
  size_t bytes() const {
    return color.size() + depth.size() * sizeof(float) + labels.size() * sizeof(int32_t);
  }
};

/// Keyframes whose view overlaps the current frame: `samples` valid pixels of the frame are
/// back-projected (with its estimated pose) and projected into each keyframe; a keyframe
/// overlaps when any lands inside it, `border` px clear of its edges. Returns indices into
/// `keyframes`, most overlapping first.
std::vector<size_t> overlapping_keyframes(const std::vector<KeyframePose>& keyframes,
                                          const Frame& frame, const Mat4& world_to_camera,
                                          int samples, int border, uint64_t seed);

}  // namespace hierslam::slam
