#pragma once
// A procedural indoor scene and its ray caster: generates complete Replica-layout sequences
// (RGB jpg, depth png at scale 6553.5, traj.txt, cam_params.json, semantic_class/ ids and
// info_semantic.json) along a smooth hand-held-like trajectory. Same options, same bytes.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <hierslam/camera.h>
#include <hierslam/class_list.h>
#include <hierslam/dataset.h>
#include <hierslam/image.h>

namespace hierslam {

struct SynthOptions {
  int frames = 100;
  int width = 320;
  int height = 240;
  uint64_t seed = 1;
  /// Class list (read_class_list); empty = builtin_replica_classes(). Every class appears in
  /// the scene at least once.
  std::vector<ClassInfo> classes;
};

/// One rendered view of the scene.
struct SynthView {
  ImageF color;      ///< W x H x 3 in [0, 1]
  ImageF depth;      ///< W x H x 1 metres (0 where no surface)
  ImageI32 labels;   ///< W x H x 1 class ids
  Mat4 camera_to_world = Mat4::Identity();
};

class SynthScene {
 public:
  /// Builds the scene; throws hierslam::Error on a bad image size (each side 8..16384) or
  /// frames < 1.
  explicit SynthScene(const SynthOptions& options);
  ~SynthScene();
  SynthScene(SynthScene&&) noexcept;
  SynthScene& operator=(SynthScene&&) noexcept;

  /// The options as used: `classes` filled with builtin_replica_classes() when it was empty.
  const SynthOptions& options() const;
  /// The class list the scene was built from (void 0 first); same as options().classes.
  const std::vector<ClassInfo>& classes() const;
  /// Intrinsics of the generated camera (a Replica-like field of view at the chosen size).
  Intrinsics intrinsics() const;
  /// Pose of frame i (camera-to-world) on the trajectory; defined for any i, the sequence
  /// written uses 0 .. frames-1.
  Mat4 camera_to_world(int frame) const;
  /// Ray-casts the scene from frame i's pose.
  SynthView render(int frame) const;
  /// Frame i as a dataset would load it (index and timestamp i, labels, ground truth), to feed
  /// SlamSystem without writing the sequence to disk.
  Frame frame(int frame) const;
  /// Ray-casts the scene from any camera-to-world pose.
  SynthView render_pose(const Mat4& camera_to_world) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes `<out_dir>/<seq>/...` (Replica layout) and `<out_dir>/<seq>/cam_params.json`,
/// printing progress to stderr when `progress` is set.
void write_synth_sequence(const SynthOptions& options, const std::string& out_dir,
                          const std::string& seq, bool progress = true);

}  // namespace hierslam
