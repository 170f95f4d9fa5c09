#include "io/image_files.h"

#include <hierslam/error.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace hierslam::io {
namespace {

std::vector<uchar> read_bytes(const std::string& path, const std::string& what) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path + ": missing " + what + " (no such file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open " + what);
  std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty()) throw Error(path + ": " + what + " is an empty file");
  return bytes;
}

bool starts_with(const std::vector<uchar>& bytes, std::initializer_list<uchar> prefix) {
  return bytes.size() >= prefix.size() && std::equal(prefix.begin(), prefix.end(), bytes.begin());
}

bool ends_with(const std::vector<uchar>& bytes, std::initializer_list<uchar> suffix) {
  return bytes.size() >= suffix.size() &&
         std::equal(suffix.begin(), suffix.end(), bytes.end() - static_cast<long>(suffix.size()));
}

// Decoders do not always fail on a file that was cut off: libjpeg paints the missing rows grey
// and only warns. So a PNG must end with its IEND chunk and a JPEG with its end-of-image marker.
void check_complete(const std::vector<uchar>& bytes, const std::string& path, const std::string& what) {
  const bool png = starts_with(bytes, {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A});
  const bool jpeg = starts_with(bytes, {0xFF, 0xD8});
  if (png && !ends_with(bytes, {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82}))
    throw Error(path + ": " + what + " is truncated (the PNG has no IEND chunk at its end)");
  if (jpeg && !ends_with(bytes, {0xFF, 0xD9}))
    throw Error(path + ": " + what + " is truncated (the JPEG has no end-of-image marker)");
}

cv::Mat decode(const std::string& path, const std::string& what) {
  const std::vector<uchar> bytes = read_bytes(path, what);
  check_complete(bytes, path, what);
  cv::Mat image = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw Error(path + ": cannot decode " + what + " (corrupt or not an image)");
  return image;
}

std::string describe(const cv::Mat& m) {
  const int depth = m.depth();
  const std::string bits = depth == CV_8U || depth == CV_8S     ? "8-bit"
                           : depth == CV_16U || depth == CV_16S ? "16-bit"
                                                                : "32/64-bit";
  return bits + " with " + std::to_string(m.channels()) + " channel(s)";
}

}  // namespace

cv::Mat read_color_file(const std::string& path) {
  cv::Mat image = decode(path, "colour image");
  if (image.type() != CV_8UC3)
    throw Error(path + ": colour image must be 8-bit with 3 channels, this one is " + describe(image));
  return image;
}

cv::Mat read_depth_file(const std::string& path) {
  cv::Mat image = decode(path, "depth image");
  if (image.type() != CV_16UC1)
    throw Error(path + ": depth image must be 16-bit with 1 channel, this one is " + describe(image));
  return image;
}

cv::Mat read_label_file(const std::string& path) {
  cv::Mat image = decode(path, "label image");
  if (image.type() != CV_8UC1 && image.type() != CV_16UC1)
    throw Error(path + ": label image must be 8- or 16-bit with 1 channel, this one is " +
                describe(image));
  cv::Mat ids;
  image.convertTo(ids, CV_32S);
  return ids;
}

}  // namespace hierslam::io
