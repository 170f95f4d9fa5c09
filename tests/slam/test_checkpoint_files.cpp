// Damaged checkpoints found by fuzzing (fuzz/fuzz_checkpoint.cpp): load_checkpoint must reject
// them with a hierslam::Error, not allocate what a damaged length asks for.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <hierslam/error.h>
#include <hierslam/rasterizer.h>
#include <hierslam/slam.h>

#include "slam/checkpoint_checksum.h"
#include "test_support.h"

using namespace hierslam;

namespace {

Intrinsics tiny_intrinsics() {
  Intrinsics k;
  k.width = 8;
  k.height = 6;
  k.fx = k.fy = 8;
  k.cx = 3.5;
  k.cy = 2.5;
  return k;
}

SlamConfig tiny_config() {
  SlamConfig config;
  config.mapping.first_frame_iterations = 2;
  return config;
}

std::vector<char> read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_file(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

// Fuzzing found a checkpoint whose keyframe depth block claimed 2^31 floats (8 GB): the reader
// allocated them before reading, so a 2 KB file made it ask for 8 GB. The bytes below are the
// found length; the test writes the reader's own cap for one block, 2^36 entries (256 GB),
// which fails at once with std::bad_alloc where the check is missing.
TEST(CheckpointFile, BlockLengthBeyondTheFileIsACorruptCheckpoint) {
  const Intrinsics k = tiny_intrinsics();
  SlamSystem slam(tiny_config(), k, make_cpu_rasterizer());
  Frame frame;
  frame.intrinsics = k;
  frame.color = ImageF(k.width, k.height, 3, 0.5f);
  frame.depth = ImageF(k.width, k.height, 1, 2.0f);
  frame.gt_camera_to_world = Mat4::Identity();
  slam.process(frame);  // one keyframe: 8x6 colour, depth, no labels
  const std::string path = (hierslam::testing::scratch_dir("checkpoint-files") / "c.bin").string();
  slam.save_checkpoint(path);

  // The file ends with the keyframe's depth block (length, 48 floats), its empty label block
  // (length 0), the semantics flag and the trailer (checksum, end magic).
  std::vector<char> bytes = read_bytes(path);
  const size_t pixels = size_t(k.width) * k.height;
  const size_t depth_length_at =
      bytes.size() - slam::kCheckpointTrailerBytes - 1 - 8 - pixels * sizeof(float) - 8;
  uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + depth_length_at, 8);
  ASSERT_EQ(stored, pixels) << "the checkpoint layout changed; update the offset of the depth block";

  const unsigned char found_by_fuzzing[8] = {0x00, 0x00, 0x00, 0x80, 0x00, 0x00, 0x00, 0x00};  // 2^31
  uint64_t found = 0;
  std::memcpy(&found, found_by_fuzzing, 8);
  EXPECT_EQ(found, uint64_t(1) << 31);
  const uint64_t cap = uint64_t(1) << 36;  // Reader::vec's largest accepted count
  for (const uint64_t length : {cap, found}) {
    std::memcpy(bytes.data() + depth_length_at, &length, 8);
    // Sealed again, so that the length check is reached, not the checksum (a crafted file can
    // carry a right checksum).
    slam::reseal_checkpoint(bytes.data(), bytes.size());
    write_file(path, bytes);
    SlamSystem fresh(tiny_config(), k, make_cpu_rasterizer());
    try {
      fresh.load_checkpoint(path);
      ADD_FAILURE() << "a depth block of " << length << " floats was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("corrupt checkpoint"), std::string::npos) << e.what();
    }
  }
}
