// Checkpoints: one binary file holding everything the loop carries from frame to frame (the
// map, keyframes, poses, scene radius, the loss of the last frame). Random draws are keyed by
// frame (random.h) and the mapping optimizer is re-created every step, so nothing else is
// needed for a resumed run to match an uninterrupted one bit for bit. The file is written to
// a temporary name and renamed, so a run stopped while writing keeps the previous checkpoint.
//
// Layout: magic, the fields, a 64-bit FNV-1a checksum of everything before it, magic again.
// The checksum is verified before anything is parsed, so a damaged file (a flipped byte, a cut)
// is refused as a whole instead of resuming with different numbers.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include <hierslam/error.h>
#include <hierslam/slam.h>

#include "slam/checkpoint_checksum.h"
#include "slam/system_state.h"

namespace hierslam {
namespace {

constexpr char kMagic[8] = {'H', 'S', 'C', 'K', 'P', 'T', '0', '3'};

using slam::Checksum;

class Writer {
 public:
  explicit Writer(std::ofstream& out) : out_(out) {}
  void raw(const void* p, size_t n) {
    out_.write(static_cast<const char*>(p), std::streamsize(n));
    sum_.add(p, n);
  }
  template <typename T>
  void pod(const T& v) { raw(&v, sizeof v); }
  template <typename T>
  void vec(const std::vector<T>& v) {
    pod(uint64_t(v.size()));
    raw(v.data(), v.size() * sizeof(T));
  }
  void floats(const float* p, size_t n) {
    pod(uint64_t(n));
    raw(p, n * sizeof(float));
  }
  void str(const std::string& s) { vec(std::vector<char>(s.begin(), s.end())); }
  void mat(const Mat4& m) { raw(m.data(), sizeof(double) * 16); }
  /// The checksum of everything written so far, then the closing magic.
  void close() {
    const uint64_t sum = sum_.value();
    out_.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    out_.write(kMagic, sizeof kMagic);
  }

 private:
  std::ofstream& out_;
  Checksum sum_;
};

// Checks the end marker and the checksum of the whole file, reading it once in blocks.
void verify_checkpoint_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(path + ": cannot open checkpoint");
  const std::streamoff size = in.tellg();
  constexpr std::streamoff kTrailer = slam::kCheckpointTrailerBytes;
  char magic[8] = {};
  in.seekg(0);
  in.read(magic, sizeof magic);
  if (!in || std::memcmp(magic, kMagic, sizeof magic) != 0)
    throw Error(path + ": not a hierslam checkpoint (or of another version)");
  if (size < std::streamoff(sizeof kMagic) + kTrailer)
    throw Error(path + ": corrupt checkpoint (it ends early: " + std::to_string(size) + " bytes)");
  Checksum sum;
  sum.add(magic, sizeof magic);
  std::vector<char> block(1 << 20);
  for (std::streamoff left = size - kTrailer - std::streamoff(sizeof magic); left > 0;) {
    const std::streamoff n = std::min<std::streamoff>(left, std::streamoff(block.size()));
    in.read(block.data(), n);
    if (!in) throw Error(path + ": cannot read the checkpoint");
    sum.add(block.data(), size_t(n));
    left -= n;
  }
  uint64_t stored = 0;
  char end[8] = {};
  in.read(reinterpret_cast<char*>(&stored), sizeof stored);
  in.read(end, sizeof end);
  if (!in || std::memcmp(end, kMagic, sizeof end) != 0)
    throw Error(path + ": corrupt checkpoint (no end marker: the file is cut short or overwritten)");
  if (stored != sum.value())
    throw Error(path + ": corrupt checkpoint (its checksum does not match its contents: the file "
                "was damaged after it was written); nothing was resumed");
}

class Reader {
 public:
  Reader(std::ifstream& in, std::string path) : in_(in), path_(std::move(path)) {
    in_.seekg(0, std::ios::end);
    file_size_ = static_cast<uint64_t>(in_.tellg());
    in_.seekg(0);
  }
  template <typename T>
  T pod() {
    T v;
    read(&v, sizeof v);
    return v;
  }
  template <typename T>
  std::vector<T> vec(uint64_t max_count = uint64_t(1) << 36) {
    const uint64_t n = pod<uint64_t>();
    if (n > max_count) fail("a block claims " + std::to_string(n) + " entries");
    require(n, sizeof(T), "a block");
    std::vector<T> v(n);
    read(v.data(), n * sizeof(T));
    return v;
  }
  std::string str() {
    const auto v = vec<char>(1 << 24);
    return std::string(v.begin(), v.end());
  }
  Mat4 mat() {
    Mat4 m;
    read(m.data(), sizeof(double) * 16);
    return m;
  }
  /// Fails unless `count` items of at least `bytes_each` bytes fit in the rest of the file, so
  /// that a damaged count cannot make the reader allocate more than the file could fill.
  void require(uint64_t count, uint64_t bytes_each, const std::string& what) {
    const uint64_t left = file_size_ - static_cast<uint64_t>(in_.tellg());
    if (count > left / bytes_each)
      fail(what + " claims " + std::to_string(count) + " entries, more than the " +
           std::to_string(left) + " bytes left in the file hold");
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(path_ + ": corrupt checkpoint (" + what + ")");
  }

 private:
  void read(void* p, size_t bytes) {
    in_.read(reinterpret_cast<char*>(p), std::streamsize(bytes));
    if (!in_) fail("it ends early");
  }
  std::ifstream& in_;
  std::string path_;
  uint64_t file_size_ = 0;
};

// The map of a checkpoint (D semantic channels), its buffers checked against each other.
GaussianMap read_map(Reader& r, int D) {
  auto means = r.vec<float>(), log_radii = r.vec<float>(), colors = r.vec<float>(),
       opacity = r.vec<float>(), semantics = r.vec<float>();
  const size_t n = log_radii.size();
  if (means.size() != 3 * n || colors.size() != 3 * n || opacity.size() != n ||
      semantics.size() != size_t(D) * n)
    r.fail("map buffers of different lengths");
  GaussianMap map(D);
  map.resize(n);
  std::copy(means.begin(), means.end(), map.means());
  std::copy(log_radii.begin(), log_radii.end(), map.log_radii());
  std::copy(colors.begin(), colors.end(), map.colors());
  std::copy(opacity.begin(), opacity.end(), map.opacity_logits());
  std::copy(semantics.begin(), semantics.end(), map.semantics());
  return map;
}

// The keyframe list into `keyframes`, each image checked against its intrinsics.
void read_keyframes(Reader& r, slam::KeyframeStore& keyframes) {
  const uint64_t kf_count = r.pod<uint64_t>();
  if (kf_count > (uint64_t(1) << 24)) r.fail("keyframe count");
  // A keyframe holds at least its index, pose, intrinsics and three block lengths.
  r.require(kf_count, sizeof(int32_t) + sizeof(double) * 16 + sizeof(Intrinsics) + 3 * sizeof(uint64_t),
            "the keyframe list");
  for (uint64_t i = 0; i < kf_count; ++i) {
    slam::Keyframe k;
    k.index = r.pod<int32_t>();
    k.world_to_camera = r.mat();
    k.intrinsics = r.pod<Intrinsics>();
    k.color = r.vec<uint8_t>();
    k.depth = r.vec<float>();
    k.labels = r.vec<int32_t>();
    const size_t px = size_t(k.intrinsics.width) * k.intrinsics.height;
    if (k.color.size() != 3 * px || k.depth.size() != px || (!k.labels.empty() && k.labels.size() != px))
      r.fail("keyframe image sizes");
    keyframes.add(std::move(k));
  }
}

}  // namespace

void SlamSystem::save_checkpoint(const std::string& path) const {
  const Impl& s = *impl_;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(tmp + ": cannot write checkpoint");
    Writer w(out);
    w.raw(kMagic, sizeof kMagic);
    w.str(slam_config_to_json(s.config));
    w.pod(s.intrinsics);
    w.pod(uint64_t(s.num_frames));
    w.pod(s.scene_radius);
    w.pod(s.last_loss_per_pixel);
    w.pod(uint64_t(s.trajectory.size()));
    for (const Mat4& m : s.trajectory) w.mat(m);
    const size_t n = s.map.size();
    const int D = s.map.semantic_dims();
    w.pod(int32_t(D));
    w.floats(s.map.means(), 3 * n);
    w.floats(s.map.log_radii(), n);
    w.floats(s.map.colors(), 3 * n);
    w.floats(s.map.opacity_logits(), n);
    w.floats(s.map.semantics(), size_t(D) * n);
    w.pod(uint64_t(s.keyframes.size()));
    for (size_t i = 0; i < s.keyframes.size(); ++i) {  // spilled ones read back, one at a time
      const std::shared_ptr<const slam::Keyframe> held = s.keyframes.get(i);
      const slam::Keyframe& k = *held;
      w.pod(int32_t(k.index));
      w.mat(k.world_to_camera);
      w.pod(k.intrinsics);
      w.vec(k.color);
      w.vec(k.depth);
      w.vec(k.labels);
    }
    // The semantic head F and its Adam state (its optimizer lives across mapping steps).
    w.pod(uint8_t(s.semantics ? 1 : 0));
    if (s.semantics) {
      const LinearHead& head = s.semantics->head();
      const AdamState adam = head.optimizer_state();
      w.vec(head.parameters());
      w.vec(adam.first_moment);
      w.vec(adam.second_moment);
      w.pod(int32_t(adam.steps));
    }
    w.close();  // checksum, then the magic again: a complete file
    if (!out) throw Error(tmp + ": writing the checkpoint failed (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error(path + ": cannot move the checkpoint into place (" + ec.message() + ")");
}

void SlamSystem::load_checkpoint(const std::string& path) {
  verify_checkpoint_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open checkpoint");
  Reader r(in, path);
  char magic[8];
  in.read(magic, sizeof magic);
  if (!in || std::memcmp(magic, kMagic, sizeof magic) != 0)
    throw Error(path + ": not a hierslam checkpoint (or of another version)");
  Impl& s = *impl_;
  const std::string config_json = r.str();
  if (config_json != slam_config_to_json(s.config))
    throw Error(path + ": the checkpoint was written with another config; resume with the "
                "config.json saved in the run folder");
  const Intrinsics K = r.pod<Intrinsics>();
  if (K.width != s.intrinsics.width || K.height != s.intrinsics.height || K.fx != s.intrinsics.fx ||
      K.fy != s.intrinsics.fy || K.cx != s.intrinsics.cx || K.cy != s.intrinsics.cy)
    throw Error(path + ": the checkpoint's intrinsics differ from the dataset's");
  const uint64_t num_frames = r.pod<uint64_t>();
  const double scene_radius = r.pod<double>();
  const double last_loss = r.pod<double>();
  const uint64_t frames = r.pod<uint64_t>();
  if (frames > (uint64_t(1) << 32)) r.fail("frame count");
  r.require(frames, sizeof(double) * 16, "the trajectory");
  std::vector<Mat4> trajectory(frames);
  for (auto& m : trajectory) m = r.mat();
  const int32_t D = r.pod<int32_t>();
  if (D != s.map.semantic_dims())
    throw Error(path + ": the checkpoint's map has " + std::to_string(D) +
                " semantic channels, this run " + std::to_string(s.map.semantic_dims()));
  GaussianMap map = read_map(r, D);
  // Into a store of their own (spilling past the budget as they come), which replaces the
  // current keyframes only once the whole file has been read.
  slam::KeyframeStore keyframes = s.keyframes.staging();
  read_keyframes(r, keyframes);
  const bool has_semantics = r.pod<uint8_t>() != 0;
  if (has_semantics != bool(s.semantics))
    throw Error(path + ": the checkpoint was written " + (has_semantics ? "with" : "without") +
                " semantics, this run is " + (s.semantics ? "with" : "without"));
  std::vector<float> head_params;
  AdamState head_adam;
  if (has_semantics) {
    head_params = r.vec<float>();
    head_adam.first_moment = r.vec<float>();
    head_adam.second_moment = r.vec<float>();
    head_adam.steps = r.pod<int32_t>();
    if (head_params.size() != s.semantics->head().parameters().size())
      throw Error(path + ": the checkpoint's semantic head does not fit this tree");
  }
  r.pod<uint64_t>();  // the checksum, verified above
  char end[8];
  in.read(end, sizeof end);
  if (!in || std::memcmp(end, kMagic, sizeof end) != 0) r.fail("no end marker where the fields end");

  s.num_frames = num_frames;
  s.scene_radius = scene_radius;
  s.last_loss_per_pixel = last_loss;
  s.trajectory = std::move(trajectory);
  s.map = std::move(map);
  s.keyframes.take_over(std::move(keyframes));
  s.last_frame.reset();  // map_step() needs a newly tracked frame after a restore
  s.last_frame_is_keyframe = false;
  if (has_semantics) {
    s.semantics->head().parameters() = std::move(head_params);
    s.semantics->head().restore_optimizer_state(std::move(head_adam));
  }
}

}  // namespace hierslam
