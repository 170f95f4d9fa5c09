// The one Dataset implementation: a SequenceIndex plus the options, reading frames on demand.
#include "io/dataset_common.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "io/image_files.h"
#include "io/pose_files.h"

namespace hierslam::io {
namespace {

std::string size_text(const cv::Size& s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

void check_options(const DatasetOptions& options, const SequenceIndex& index) {
  const std::string where = index.kind + " " + index.path + ": ";
  if (!(options.downscale > 0) || !std::isfinite(options.downscale))
    throw Error(where + "downscale must be a positive factor, got " + std::to_string(options.downscale));
  if (options.stride < 1) throw Error(where + "stride must be >= 1, got " + std::to_string(options.stride));
  const Intrinsics& k = index.intrinsics;
  if (options.crop_edge < 0 || 2 * options.crop_edge >= k.width || 2 * options.crop_edge >= k.height)
    throw Error(where + "crop_edge " + std::to_string(options.crop_edge) + " leaves nothing of the " +
                std::to_string(k.width) + "x" + std::to_string(k.height) + " images");
  const Intrinsics out = delivered_intrinsics(k, options);
  if (out.width < 1 || out.height < 1)
    throw Error(where + "downscale " + std::to_string(options.downscale) + " leaves images of " +
                std::to_string(out.width) + "x" + std::to_string(out.height));
}

class FileDataset final : public Dataset {
 public:
  FileDataset(SequenceIndex index, const DatasetOptions& options)
      : index_(std::move(index)), options_(options) {
    check_options(options_, index_);
    delivered_ = delivered_intrinsics(index_.intrinsics, options_);

    // Keep every stride-th frame, at most max_frames of them.
    std::vector<FrameSource> kept;
    for (size_t i = 0; i < index_.frames.size(); i += static_cast<size_t>(options_.stride)) {
      if (options_.max_frames >= 0 && kept.size() >= static_cast<size_t>(options_.max_frames)) break;
      kept.push_back(std::move(index_.frames[i]));
    }
    index_.frames = std::move(kept);

    has_labels_ = options_.load_labels && !index_.frames.empty() && !index_.frames[0].labels_path.empty();
  }

  std::string kind() const override { return index_.kind; }
  std::string path() const override { return index_.path; }
  size_t size() const override { return index_.frames.size(); }
  Intrinsics intrinsics() const override { return delivered_; }
  bool has_labels() const override { return has_labels_; }
  std::vector<ClassInfo> classes() const override { return index_.classes; }
  std::vector<std::string> notes() const override { return index_.notes; }

  Frame load(size_t i) const override {
    const FrameSource& source = at(i);
    const cv::Size stored(index_.intrinsics.width, index_.intrinsics.height);

    const cv::Mat depth = read_depth_file(source.depth_path);
    if (depth.size() != stored)
      throw Error(source.depth_path + ": depth image is " + size_text(depth.size()) +
                  " but the camera intrinsics are for " + size_text(stored));

    cv::Mat color = read_color_file(source.color_path);
    if (index_.resize_to_depth && color.size() != stored) {
      cv::Mat resized;
      const bool shrinking = color.cols > stored.width;
      cv::resize(color, resized, stored, 0, 0, shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
      color = resized;
    } else if (color.size() != stored) {
      throw Error(source.color_path + ": colour image is " + size_text(color.size()) +
                  " but the depth image and intrinsics are " + size_text(stored));
    }

    cv::Mat labels;
    if (has_labels_) {
      labels = read_label_file(source.labels_path);
      if (index_.resize_to_depth && labels.size() != stored) {
        cv::Mat resized;
        cv::resize(labels, resized, stored, 0, 0, cv::INTER_NEAREST);
        labels = resized;
      } else if (labels.size() != stored) {
        throw Error(source.labels_path + ": label image is " + size_text(labels.size()) +
                    " but the depth image and intrinsics are " + size_text(stored));
      }
    }

    Frame frame = build_frame(color, depth, labels, index_.depth_scale, options_.crop_edge, delivered_);
    frame.index = static_cast<int>(i);
    frame.timestamp = timestamp(i);
    frame.gt_camera_to_world = ground_truth(i);
    return frame;
  }

  std::optional<Mat4> ground_truth(size_t i) const override {
    const FrameSource& source = at(i);
    return source.pose_path.empty() ? source.gt_camera_to_world : read_pose_matrix_file(source.pose_path);
  }

  double timestamp(size_t i) const override {
    return at(i).timestamp.value_or(static_cast<double>(i));
  }

 private:
  const FrameSource& at(size_t i) const {
    if (i >= size())
      throw Error(index_.kind + " " + index_.path + ": frame " + std::to_string(i) +
                  " out of range (the dataset has " + std::to_string(size()) + ")");
    return index_.frames[i];
  }

  SequenceIndex index_;  // frames already thinned by stride and max_frames
  DatasetOptions options_;
  Intrinsics delivered_;
  bool has_labels_ = false;
};

}  // namespace

std::unique_ptr<Dataset> make_file_dataset(SequenceIndex index, const DatasetOptions& options) {
  return std::make_unique<FileDataset>(std::move(index), options);
}

}  // namespace hierslam::io
