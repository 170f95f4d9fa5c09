#pragma once
// What the four dataset readers share.
//
// Opening a sequence is split in two: a per-dataset *indexer* (replica.cpp, scannet.cpp,
// tum.cpp, icl.cpp) finds the files of every frame, the intrinsics and the class list and
// returns them as a SequenceIndex; one Dataset implementation (file_dataset.cpp) then applies
// the DatasetOptions and reads, checks, crops and resizes a frame's files on load().
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include <hierslam/dataset.h>
#include <hierslam/error.h>

namespace hierslam::io {

/// The files of one frame, found when the sequence is opened and read on load().
struct FrameSource {
  std::string color_path;
  std::string depth_path;
  std::string labels_path;  ///< empty: the dataset has no label images
  /// Ground truth known when the sequence was opened (Replica, TUM, ICL) ...
  std::optional<Mat4> gt_camera_to_world;
  /// ... or a file to read it from on load (ScanNet's pose/%d.txt); empty when none.
  std::string pose_path;
  std::optional<double> timestamp;  ///< the dataset's own (TUM); absent: the frame index
};

struct SequenceIndex {
  std::string kind;  ///< "replica", "scannet", "tum" or "icl"
  std::string path;  ///< the sequence folder
  /// Intrinsics of the depth images as stored, before crop and resize.
  Intrinsics intrinsics;
  double depth_scale = 1;  ///< metres = file value / depth_scale
  /// Resize colour and labels to the depth resolution (ScanNet stores colour at 1296x968 and
  /// depth at 640x480; the depth intrinsics then hold for both). Otherwise a colour or label
  /// image of another size than the depth is an error.
  bool resize_to_depth = false;
  std::vector<ClassInfo> classes;
  std::vector<FrameSource> frames;  ///< every frame of the sequence, in order
  /// What the indexer noticed and accepted, for the log (Dataset::notes).
  std::vector<std::string> notes;
};

// The indexers, one per dataset kind. Each throws hierslam::Error saying where it looked and how
// the dataset is laid out when `<data_root>/<sequence>` is missing.
SequenceIndex index_replica(const std::string& data_root, const std::string& sequence);
SequenceIndex index_scannet(const std::string& data_root, const std::string& sequence);
SequenceIndex index_tum(const std::string& data_root, const std::string& sequence);
SequenceIndex index_icl(const std::string& data_root, const std::string& sequence);

/// The Dataset over an index: applies stride, max_frames, crop_edge and downscale.
/// Throws hierslam::Error on options that make no sense for the sequence.
std::unique_ptr<Dataset> make_file_dataset(SequenceIndex index, const DatasetOptions& options);

// ---- Folders -------------------------------------------------------------------------------

/// A file whose name is prefix + decimal number + extension.
struct NumberedFile {
  long number = 0;
  std::filesystem::path path;
};

/// The files of `dir` named prefix<digits><extension> (e.g. "frame000012.jpg"), sorted by their
/// number (so "10.jpg" comes after "2.jpg"). Empty when the folder does not exist.
std::vector<NumberedFile> numbered_files(const std::filesystem::path& dir, const std::string& prefix,
                                         const std::string& extension);

/// Throws naming the first missing file when the numbers of `files` (sorted) are not consecutive:
/// datasets that number their frames one by one and match poses by position (Replica, ICL) would
/// otherwise drop a frame and shift what follows. `name_of` gives the file name of a number.
void require_consecutive(const std::vector<NumberedFile>& files, const std::filesystem::path& dir,
                         const std::function<std::string(long)>& name_of);

/// The first of `candidates` that is a regular file, if any.
std::optional<std::filesystem::path> first_existing_file(
    const std::vector<std::filesystem::path>& candidates);

/// The error for a missing sequence folder: "<kind>: no sequence at <path>; expected <layout>",
/// then, for the kinds scripts/get_dataset.sh fetches (replica, tum, icl), "; fetch it with:
/// scripts/get_dataset.sh <kind> [<seq>]".
Error missing_sequence_error(const std::string& kind, const std::filesystem::path& sequence_dir,
                             const std::string& layout);

// ---- Frame building ------------------------------------------------------------------------

/// Intrinsics of frames cut by options.crop_edge on every border, then resized by
/// options.downscale.
Intrinsics delivered_intrinsics(const Intrinsics& stored, const DatasetOptions& options);

/// Crops `crop_edge` pixels from every border of the stored images and resizes them to the
/// delivered size: colour by area averaging (linear when enlarging), depth and labels by nearest
/// neighbour. Converts colour from OpenCV's BGR bytes to RGB in [0, 1], depth to metres with 0
/// where invalid. `labels` may be empty (CV_32SC1 otherwise).
Frame build_frame(const cv::Mat& color_bgr8, const cv::Mat& depth16, const cv::Mat& labels32,
                  double depth_scale, int crop_edge, const Intrinsics& delivered);

}  // namespace hierslam::io
