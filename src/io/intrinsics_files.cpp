#include "io/intrinsics_files.h"

#include <hierslam/error.h>

#include <cmath>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "io/pose_files.h"

namespace hierslam::io {
namespace {

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open camera intrinsics");
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw Error(path + ": not valid JSON (" + e.what() + ")");
  }
}

double number_field(const nlohmann::json& object, const char* key, const std::string& path) {
  if (!object.contains(key) || !object[key].is_number())
    throw Error(path + ": needs a number \"" + key + "\"");
  return object[key].get<double>();
}

// An image size: a whole number from 1 to INT_MAX, checked before it is converted to int (a
// conversion of a double outside int's range is undefined behaviour).
int size_field(const nlohmann::json& object, const char* key, const std::string& path) {
  const double v = number_field(object, key, path);
  if (!(v >= 1 && v <= std::numeric_limits<int>::max()) || v != std::floor(v))
    throw Error(path + ": \"" + key + "\" must be a positive whole number of pixels, not " +
                object[key].dump());
  return static_cast<int>(v);
}

Intrinsics checked(const Intrinsics& k, const std::string& path) {
  if (!k.valid())
    throw Error(path + ": invalid intrinsics (focal lengths and image size must be positive)");
  return k;
}

}  // namespace

CamParams read_cam_params_json(const std::string& path) {
  const nlohmann::json j = read_json(path);
  if (!j.is_object() || !j.contains("camera") || !j["camera"].is_object())
    throw Error(path + ": expected {\"camera\": {\"w\", \"h\", \"fx\", \"fy\", \"cx\", \"cy\", \"scale\"}}");
  const nlohmann::json& cam = j["camera"];
  CamParams params;
  Intrinsics& k = params.intrinsics;
  k.width = size_field(cam, "w", path);
  k.height = size_field(cam, "h", path);
  k.fx = number_field(cam, "fx", path);
  k.fy = number_field(cam, "fy", path);
  k.cx = number_field(cam, "cx", path);
  k.cy = number_field(cam, "cy", path);
  checked(k, path);
  if (cam.contains("scale")) {
    params.depth_scale = number_field(cam, "scale", path);
    if (!(*params.depth_scale > 0)) throw Error(path + ": \"scale\" (the depth scale) must be positive");
  }
  return params;
}

Intrinsics read_open3d_intrinsics_json(const std::string& path) {
  const nlohmann::json j = read_json(path);
  if (!j.is_object()) throw Error(path + ": expected an Open3D camera intrinsic object");
  Intrinsics k;
  k.width = size_field(j, "width", path);
  k.height = size_field(j, "height", path);
  if (!j.contains("intrinsic_matrix") || !j["intrinsic_matrix"].is_array() ||
      j["intrinsic_matrix"].size() != 9)
    throw Error(path + ": needs \"intrinsic_matrix\", 9 numbers (a column-major 3x3)");
  const nlohmann::json& m = j["intrinsic_matrix"];
  for (const auto& v : m)
    if (!v.is_number()) throw Error(path + ": \"intrinsic_matrix\" holds a value that is not a number");
  // Column-major: K(0,0) = m[0], K(1,1) = m[4], K(0,2) = m[6], K(1,2) = m[7].
  k.fx = m[0].get<double>();
  k.fy = m[4].get<double>();
  k.cx = m[6].get<double>();
  k.cy = m[7].get<double>();
  return checked(k, path);
}

Intrinsics read_scannet_intrinsics(const std::string& path, int width, int height) {
  const Mat4 K = read_matrix4_file(path, "camera intrinsics");
  Intrinsics k;
  k.fx = K(0, 0);
  k.fy = K(1, 1);
  k.cx = K(0, 2);
  k.cy = K(1, 2);
  k.width = width;
  k.height = height;
  return checked(k, path);
}

}  // namespace hierslam::io
