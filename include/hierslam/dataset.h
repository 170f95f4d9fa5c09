#pragma once
// RGB-D datasets behind one interface: Replica (NICE-SLAM layout, Semantic-NeRF labels),
// ScanNet, TUM RGB-D and ICL-NUIM (Open3D layout).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <hierslam/camera.h>
#include <hierslam/class_list.h>
#include <hierslam/image.h>

namespace hierslam {

struct Frame {
  int index = 0;                 ///< position in the dataset (after stride and max_frames)
  double timestamp = 0;          ///< the dataset's timestamp (TUM), else the frame index
  ImageF color;                  ///< W x H x 3, RGB in [0, 1]
  ImageF depth;                  ///< W x H x 1, metres; 0 where invalid (NaN, inf, 0 in the file)
  ImageI32 labels;               ///< W x H x 1 class ids (0 = void); empty when the dataset has none
  std::optional<Mat4> gt_camera_to_world;  ///< ground truth, absent when missing or invalid
  Intrinsics intrinsics;
};

struct DatasetOptions {
  /// Resize every image by this factor after cropping (0.5 halves each side). Depth and labels
  /// are resized with nearest neighbour so that no depth is invented across edges.
  double downscale = 1.0;
  /// Pixels cropped from every border before resizing (as SplaTAM's crop_edge).
  int crop_edge = 0;
  /// Use every stride-th image, at most max_frames of them (-1: all).
  int stride = 1;
  int max_frames = -1;
  /// Load the semantic label images when the dataset has them.
  bool load_labels = true;
};

class Dataset {
 public:
  virtual ~Dataset() = default;
  /// "replica", "scannet", "tum" or "icl".
  virtual std::string kind() const = 0;
  /// The sequence folder.
  virtual std::string path() const = 0;
  /// Number of frames: the number of images (after stride and max_frames).
  virtual size_t size() const = 0;
  /// Intrinsics of the frames as delivered (after crop and resize).
  virtual Intrinsics intrinsics() const = 0;
  /// Whether frames carry label images.
  virtual bool has_labels() const = 0;
  /// The dataset's class list (empty when it has none).
  virtual std::vector<ClassInfo> classes() const = 0;
  /// What opening the sequence noticed and accepted, one line each, for the log: poses projected
  /// onto the nearest rigid transform (how many, the largest error), default intrinsics used
  /// for a missing camera file.
  virtual std::vector<std::string> notes() const { return {}; }
  /// Reads frame i; throws hierslam::Error naming the file on a missing, corrupt or mis-sized file.
  virtual Frame load(size_t i) const = 0;
  /// Frame i's ground-truth camera-to-world pose (what load(i) would give), without its images.
  virtual std::optional<Mat4> ground_truth(size_t i) const = 0;
  /// Frame i's timestamp (what load(i) would give).
  virtual double timestamp(size_t i) const = 0;
};

/// Opens `<data_root>/<sequence>` as a dataset of the given kind. Throws hierslam::Error saying
/// where it looked and how the dataset is laid out when the sequence is missing.
std::unique_ptr<Dataset> open_dataset(const std::string& kind, const std::string& data_root,
                                      const std::string& sequence,
                                      const DatasetOptions& options = {});

/// Trajectories in the TUM format: `timestamp tx ty tz qx qy qz qw`, camera-to-world.
struct StampedPose {
  double timestamp = 0;
  Mat4 camera_to_world = Mat4::Identity();
};
std::vector<StampedPose> read_tum_trajectory(const std::string& path);
void write_tum_trajectory(const std::string& path, const std::vector<StampedPose>& poses);

}  // namespace hierslam
