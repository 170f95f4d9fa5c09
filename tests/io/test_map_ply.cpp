// The map as a 3DGS PLY file.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/map_io.h>

#include <cstring>
#include <random>

#include "io_fixtures.h"

using namespace hierslam;
using namespace hierslam::testing;

namespace {

GaussianMap random_map(int D, size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2, 2), c(0, 1);
  GaussianMap map(D);
  std::vector<float> sem(static_cast<size_t>(D));
  for (size_t i = 0; i < n; ++i) {
    const float mean[3] = {u(rng), u(rng), u(rng)};
    const float color[3] = {c(rng), c(rng), c(rng)};
    for (float& s : sem) s = u(rng);
    map.add(mean, u(rng), color, u(rng), D > 0 ? sem.data() : nullptr);
  }
  return map;
}

void expect_same(const GaussianMap& a, const GaussianMap& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.semantic_dims(), b.semantic_dims());
  const size_t n = a.size(), D = static_cast<size_t>(a.semantic_dims());
  for (size_t k = 0; k < 3 * n; ++k) {
    EXPECT_EQ(a.means()[k], b.means()[k]);
    EXPECT_NEAR(a.colors()[k], b.colors()[k], 1e-6);  // through f_dc and back
  }
  for (size_t k = 0; k < n; ++k) {
    EXPECT_EQ(a.log_radii()[k], b.log_radii()[k]);
    EXPECT_EQ(a.opacity_logits()[k], b.opacity_logits()[k]);
  }
  for (size_t k = 0; k < D * n; ++k) EXPECT_EQ(a.semantics()[k], b.semantics()[k]);
}

// The header of a PLY file (up to and including "end_header\n") and the float data after it.
std::pair<std::string, std::vector<float>> split_ply(const fs::path& path) {
  const std::string bytes = read_bytes(path);
  const size_t end = bytes.find("end_header\n") + std::strlen("end_header\n");
  std::vector<float> data((bytes.size() - end) / sizeof(float));
  std::memcpy(data.data(), bytes.data() + end, data.size() * sizeof(float));
  return {bytes.substr(0, end), data};
}

}  // namespace

TEST(MapPly, RoundTripWithoutSemantics) {
  const fs::path dir = scratch_dir("ply-d0");
  const GaussianMap map = random_map(0, 50, 1);
  save_map_ply((dir / "map.ply").string(), map);
  expect_same(map, load_map_ply((dir / "map.ply").string()));
}

TEST(MapPly, RoundTripWithSemantics) {
  const fs::path dir = scratch_dir("ply-d5");
  const GaussianMap map = random_map(5, 40, 2);
  save_map_ply((dir / "map.ply").string(), map);
  const GaussianMap back = load_map_ply((dir / "map.ply").string());
  EXPECT_EQ(back.semantic_dims(), 5);
  expect_same(map, back);
}

TEST(MapPly, EmptyMapRoundTrips) {
  const fs::path dir = scratch_dir("ply-empty");
  save_map_ply((dir / "map.ply").string(), GaussianMap(3));
  const GaussianMap back = load_map_ply((dir / "map.ply").string());
  EXPECT_EQ(back.size(), 0u);
  EXPECT_EQ(back.semantic_dims(), 3);
}

TEST(MapPly, LayoutIsThe3dgsOne) {
  const fs::path dir = scratch_dir("ply-layout");
  GaussianMap map(2);
  const float mean[3] = {1, 2, 3}, color[3] = {0.5f, 1.0f, 0.0f}, sem[2] = {7, 8};
  map.add(mean, -1.5f, color, 0.25f, sem);
  save_map_ply((dir / "map.ply").string(), map);
  const auto [header, data] = split_ply(dir / "map.ply");
  EXPECT_EQ(header,
            "ply\nformat binary_little_endian 1.0\ncomment hierslam map\nelement vertex 1\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\n"
            "property float opacity\n"
            "property float scale_0\nproperty float scale_1\nproperty float scale_2\n"
            "property float rot_0\nproperty float rot_1\nproperty float rot_2\nproperty float rot_3\n"
            "property float sem_0\nproperty float sem_1\nend_header\n");
  ASSERT_EQ(data.size(), 16u);
  const std::vector<float> expected = {1, 2, 3, 0, 0.5f / 0.28209479f, -0.5f / 0.28209479f, 0.25f,
                                       -1.5f, -1.5f, -1.5f, 1, 0, 0, 0, 7, 8};
  for (size_t k = 0; k < expected.size(); ++k) EXPECT_FLOAT_EQ(data[k], expected[k]) << k;
}

TEST(MapPly, Errors) {
  const fs::path dir = scratch_dir("ply-errors");
  const std::string path = (dir / "map.ply").string();
  const auto message = [&] {
    try {
      load_map_ply(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // Missing file.
  EXPECT_NE(message().find(path), std::string::npos);
  // Truncated data.
  save_map_ply(path, random_map(5, 30, 3));
  cut_in_half(path);
  EXPECT_NE(message().find("truncated"), std::string::npos) << message();
  EXPECT_NE(message().find(path), std::string::npos);
  // Bad headers.
  write_text(path, "not a ply\n");
  EXPECT_NE(message().find(path), std::string::npos);
  write_text(path, "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n");
  EXPECT_NE(message().find("ascii"), std::string::npos) << message();
  write_text(path, "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nend_header\n");
  EXPECT_NE(message().find("no property y"), std::string::npos) << message();
  write_text(path, "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n");
  EXPECT_NE(message().find("end_header"), std::string::npos) << message();
}

// A vertex count whose data size wraps around 64 bits (2^61 vertices of 14 floats: 7 x 2^64
// bytes, 0 once wrapped) passed the size check, and the reader then asked std::vector for
// 2^61 x 14 floats: std::length_error instead of an Error. Input made by hand after reading
// the code; fuzz_map_ply crashes on it without the fix.
TEST(MapPly, VertexCountWhoseSizeWrapsIsTruncated) {
  const fs::path dir = scratch_dir("ply-wrap");
  const std::string path = (dir / "map.ply").string();
  write_text(path,
             "ply\nformat binary_little_endian 1.0\nelement vertex 2305843009213693952\n"
             "property float x\nproperty float y\nproperty float z\n"
             "property float f_dc_0\nproperty float f_dc_1\nproperty float f_dc_2\n"
             "property float opacity\n"
             "property float scale_0\nproperty float scale_1\nproperty float scale_2\n"
             "property float rot_0\nproperty float rot_1\nproperty float rot_2\nproperty float rot_3\n"
             "end_header\n");
  try {
    load_map_ply(path);
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated: the header announces 2305843009213693952 vertices"),
              std::string::npos)
        << e.what();
  }
}
