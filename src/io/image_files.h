#pragma once
// Reading a dataset's image files, with checks that name the file: missing, empty, cut short,
// undecodable, or holding the wrong pixel type for what it is meant to be.
#include <string>

#include <opencv2/core.hpp>

namespace hierslam::io {

/// An 8-bit, 3-channel colour image (JPEG or PNG), in OpenCV's BGR order.
cv::Mat read_color_file(const std::string& path);
/// A 16-bit single-channel depth image, in the file's units (not yet metres).
cv::Mat read_depth_file(const std::string& path);
/// A single-channel 8- or 16-bit image of class ids, returned as CV_32SC1.
cv::Mat read_label_file(const std::string& path);

}  // namespace hierslam::io
