#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <hierslam/class_list.h>
#include <hierslam/dataset.h>
#include <hierslam/synth.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"

using namespace hierslam;
namespace fs = std::filesystem;

namespace {

SynthOptions tiny(uint64_t seed = 1, int frames = 3) {
  SynthOptions o;
  o.frames = frames;
  o.width = 80;
  o.height = 60;
  o.seed = seed;
  return o;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Every regular file under `root`, relative to it, with its bytes.
std::map<std::string, std::string> all_files(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[fs::relative(e.path(), root).string()] = read_bytes(e.path());
  return files;
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(SynthWriter, WritesTheReplicaLayout) {
  const fs::path out = hierslam::testing::scratch_dir("synth-layout");
  const SynthOptions o = tiny();
  write_synth_sequence(o, out.string(), "room", false);
  const fs::path seq = out / "room";
  const SynthScene scene(o);
  for (int i = 0; i < o.frames; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "results/frame%06d.jpg", i);
    const cv::Mat rgb = cv::imread((seq / name).string(), cv::IMREAD_COLOR);
    std::snprintf(name, sizeof name, "results/depth%06d.png", i);
    const cv::Mat depth = cv::imread((seq / name).string(), cv::IMREAD_UNCHANGED);
    std::snprintf(name, sizeof name, "semantic_class/semantic_class_%d.png", i);
    const cv::Mat labels = cv::imread((seq / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(rgb.empty() || depth.empty() || labels.empty()) << "frame " << i;
    EXPECT_EQ(rgb.type(), CV_8UC3);
    EXPECT_EQ(depth.type(), CV_16UC1);
    EXPECT_EQ(labels.type(), CV_16UC1);
    EXPECT_EQ(depth.cols, 80);
    EXPECT_EQ(depth.rows, 60);

    const SynthView view = scene.render(i);
    double colour_error = 0;
    for (int v = 0; v < 60; ++v)
      for (int u = 0; u < 80; ++u) {
        // Depth decodes back within one step of the 6553.5 scale.
        EXPECT_NEAR(depth.at<uint16_t>(v, u) / 6553.5, view.depth.at(u, v), 1 / 6553.5);
        EXPECT_EQ(labels.at<uint16_t>(v, u), view.labels.at(u, v));
        const auto bgr = rgb.at<cv::Vec3b>(v, u);
        for (int c = 0; c < 3; ++c) colour_error += std::abs(bgr[2 - c] / 255.0 - view.color.at(u, v, c));
      }
    EXPECT_LT(colour_error / (80 * 60 * 3), 0.05) << "JPEG far from the render in frame " << i;
  }

  // traj.txt: one row-major camera-to-world per line.
  std::ifstream traj(seq / "traj.txt");
  std::string line;
  int lines = 0;
  while (std::getline(traj, line)) {
    std::istringstream in(line);
    Mat4 T;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) ASSERT_TRUE(in >> T(r, c)) << "line " << lines;
    EXPECT_EQ(T, scene.camera_to_world(lines)) << "line " << lines;
    ++lines;
  }
  EXPECT_EQ(lines, o.frames);

  const auto cam = read_json(seq / "cam_params.json")["camera"];
  EXPECT_EQ(cam["w"], 80);
  EXPECT_EQ(cam["h"], 60);
  EXPECT_DOUBLE_EQ(cam["fx"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(cam["fy"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(cam["cx"].get<double>(), 39.5);
  EXPECT_DOUBLE_EQ(cam["cy"].get<double>(), 29.5);
  EXPECT_DOUBLE_EQ(cam["scale"].get<double>(), 6553.5);

  const auto info = read_json(seq / "info_semantic.json");
  const auto builtin = builtin_replica_classes();
  ASSERT_EQ(info["classes"].size(), builtin.size() - 1);  // void left out, as Replica does
  for (size_t i = 0; i < info["classes"].size(); ++i) {
    EXPECT_EQ(info["classes"][i]["id"], builtin[i + 1].id);
    EXPECT_EQ(info["classes"][i]["name"], builtin[i + 1].name);
  }
  // read_class_list takes it back as the same list.
  const auto back = read_class_list((seq / "info_semantic.json").string());
  ASSERT_EQ(back.size(), builtin.size());
  for (size_t i = 0; i < back.size(); ++i) EXPECT_EQ(back[i].name, builtin[i].name);
  fs::remove_all(out);
}

TEST(SynthWriter, SameOptionsSameBytes) {
  const fs::path out = hierslam::testing::scratch_dir("synth-determinism");
  write_synth_sequence(tiny(9), (out / "a").string(), "s", false);
  write_synth_sequence(tiny(9), (out / "b").string(), "s", false);
  write_synth_sequence(tiny(10), (out / "c").string(), "s", false);
  const auto a = all_files(out / "a" / "s"), b = all_files(out / "b" / "s"), c = all_files(out / "c" / "s");
  EXPECT_EQ(a.size(), 3u + 3 * 3);  // traj, cam_params, info_semantic; jpg, depth, labels a frame
  EXPECT_EQ(a, b);
  ASSERT_EQ(a.size(), c.size());
  EXPECT_NE(a.at("traj.txt"), c.at("traj.txt"));
  EXPECT_NE(a.at("results/frame000000.jpg"), c.at("results/frame000000.jpg"));
  EXPECT_NE(a.at("results/depth000002.png"), c.at("results/depth000002.png"));
  EXPECT_EQ(a.at("info_semantic.json"), c.at("info_semantic.json"));
  fs::remove_all(out);
}

TEST(SynthWriter, AShorterSequenceRemovesTheFramesOfALongerOneInItsFolder) {
  const fs::path out = hierslam::testing::scratch_dir("synth-shorter");
  write_synth_sequence(tiny(1, 4), out.string(), "s", false);
  std::ofstream(out / "s" / "results" / "notes.txt") << "kept";  // not a frame: stays
  write_synth_sequence(tiny(1, 2), out.string(), "s", false);
  const auto files = all_files(out / "s");
  EXPECT_EQ(files.size(), 3u + 3 * 2 + 1);
  EXPECT_TRUE(files.count("results/frame000001.jpg"));
  EXPECT_FALSE(files.count("results/frame000002.jpg"));
  EXPECT_FALSE(files.count("results/depth000003.png"));
  EXPECT_FALSE(files.count("semantic_class/semantic_class_2.png"));
  EXPECT_TRUE(files.count("results/notes.txt"));
  EXPECT_EQ(open_dataset("replica", out.string(), "s")->size(), 2u);
  fs::remove_all(out);
}

TEST(SynthWriter, UsesTheGivenClassList) {
  const fs::path out = hierslam::testing::scratch_dir("synth-classes");
  SynthOptions o = tiny(1, 1);
  o.classes = {{0, "void"}, {5, "wall"}, {7, "floor"}, {8, "ceiling"}, {300, "teapot"}};
  write_synth_sequence(o, out.string(), "s", false);
  const auto info = read_json(out / "s" / "info_semantic.json");
  ASSERT_EQ(info["classes"].size(), 4u);
  EXPECT_EQ(info["classes"][3]["id"], 300);
  const cv::Mat labels = cv::imread((out / "s" / "semantic_class" / "semantic_class_0.png").string(),
                                    cv::IMREAD_UNCHANGED);
  for (int v = 0; v < labels.rows; ++v)
    for (int u = 0; u < labels.cols; ++u) {
      const int id = labels.at<uint16_t>(v, u);
      EXPECT_TRUE(id == 5 || id == 7 || id == 8 || id == 300) << id;
    }
  fs::remove_all(out);
}

#ifdef HIERSLAM_SYNTH_APP
namespace {
int run(const std::string& args) {
  const std::string command = std::string(HIERSLAM_SYNTH_APP) + " " + args + " >/dev/null 2>&1";
  return std::system(command.c_str());
}
}  // namespace

TEST(SynthApp, WritesASequenceAndRejectsBadInput) {
  const fs::path out = hierslam::testing::scratch_dir("synth-app");
  const std::string dir = "--out " + out.string() + " --seq s";
  EXPECT_EQ(run(dir + " --frames 2 --width 40 --height 30 --seed 3 --quiet"), 0);
  EXPECT_TRUE(fs::exists(out / "s" / "results" / "depth000001.png"));
  EXPECT_TRUE(fs::exists(out / "s" / "semantic_class" / "semantic_class_1.png"));
  EXPECT_FALSE(fs::exists(out / "s" / "results" / "depth000002.png"));

  // Plain class list: ids 1..K in file order.
  const fs::path list = out / "names.txt";
  std::ofstream(list) << "wall\nfloor\nceiling\nchair\n";
  EXPECT_EQ(run(dir + "2 --frames 1 --width 16 --height 12 --quiet --classes " + list.string()), 0);
  EXPECT_EQ(read_json(out / "s2" / "info_semantic.json")["classes"].size(), 4u);

  EXPECT_NE(run(dir + " --width 0 --quiet"), 0);
  EXPECT_NE(run(dir + " --frames 0 --quiet"), 0);
  EXPECT_NE(run(dir + " --classes " + (out / "missing.tsv").string()), 0);
  EXPECT_NE(run(dir + " --width big"), 0);
  EXPECT_NE(run("--seq s"), 0);  // --out is required
  fs::remove_all(out);
}
#endif
