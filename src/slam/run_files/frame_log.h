#pragma once
// frames.jsonl of a run folder: one JSON object per processed frame (pose, tracking and mapping
// figures; docs/formats.md, "frames.jsonl"), appended and flushed as each frame completes so
// that a viewer can follow a run while it goes. camera.json beside it gives the intrinsics the
// frames were tracked at.
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>

#include <hierslam/camera.h>
#include <hierslam/slam.h>

namespace hierslam {

class FrameLog {
 public:
  /// Opens `path` for appending. Lines of frames at or after `first_frame` (a resumed run's
  /// frames still to come, written before it stopped) are dropped first, so that every frame
  /// has one line; first_frame = 0 starts an empty file.
  FrameLog(const std::filesystem::path& path, size_t first_frame);
  /// One line for `report`: the estimate `world_to_camera`, the frame's wall seconds and the
  /// map and keyframe counts after it.
  void append(const FrameReport& report, double timestamp, const Mat4& world_to_camera, double seconds,
              size_t gaussians, size_t keyframes);

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

/// camera.json: fx, fy, cx, cy, width, height of the frames as tracked (after data.downscale).
void write_camera_json(const std::filesystem::path& path, const Intrinsics& intrinsics);

}  // namespace hierslam
