#include "slam/mapping/keyframe_store.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <utility>

#include <hierslam/error.h>

namespace hierslam::slam {
namespace {

constexpr char kRecordMagic[4] = {'H', 'S', 'K', 'F'};

struct RecordHeader {
  char magic[4];
  int32_t index;
  uint64_t color, depth, labels;  // element counts
  uint64_t checksum;              // of the payload
};

// A 64-bit checksum of the payload (FNV-1a over 8-byte words, then the tail bytes): it catches
// a damaged or overwritten record, it is no defence against deliberate tampering.
struct Checksum {
  uint64_t h = 14695981039346656037ull;
  void add(const void* data, size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    size_t i = 0;
    for (; i + 8 <= bytes; i += 8) {
      uint64_t w;
      std::memcpy(&w, p + i, 8);
      h = (h ^ w) * 1099511628211ull;
      h ^= h >> 32;
    }
    for (; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
};

std::string errno_text() { return std::strerror(errno); }

// pwrite / pread loops (both may move fewer bytes than asked).
bool write_at(int fd, const void* data, size_t bytes, uint64_t offset) {
  const auto* p = static_cast<const char*>(data);
  while (bytes > 0) {
    const ssize_t n = ::pwrite(fd, p, bytes, off_t(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n, bytes -= size_t(n), offset += uint64_t(n);
  }
  return true;
}

// Returns the bytes read: fewer than asked at the end of the file; -1 on an error.
ssize_t read_at(int fd, void* data, size_t bytes, uint64_t offset) {
  auto* p = static_cast<char*>(data);
  size_t done = 0;
  while (done < bytes) {
    const ssize_t n = ::pread(fd, p + done, bytes - done, off_t(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return -1;
    if (n == 0) break;
    done += size_t(n);
  }
  return ssize_t(done);
}

}  // namespace

size_t keyframe_budget_bytes(const MappingConfig& config) {
  // A budget below one byte would spill everything; treat any positive budget as at least 1.
  if (!(config.keyframe_memory_mb > 0)) return 0;
  return std::max<size_t>(1, size_t(config.keyframe_memory_mb * 1024.0 * 1024.0));
}

KeyframeStore::KeyframeStore(size_t budget_bytes, std::string spill_path)
    : budget_bytes_(budget_bytes), spill_path_(std::move(spill_path)) {}

KeyframeStore::~KeyframeStore() { close_spill_file(); }

void KeyframeStore::set_budget_bytes(size_t budget_bytes) {
  if (!entries_.empty()) throw Error("KeyframeStore: the budget can change only while it holds no keyframes");
  budget_bytes_ = budget_bytes;
}

void KeyframeStore::set_spill_path(const std::string& path) {
  if (fd_ >= 0)
    throw Error("keyframe spill file: cannot move it to " + path + " after keyframes were spilled to " +
                spill_path_);
  spill_path_ = path;
}

void KeyframeStore::open_spill_file() {
  if (spill_path_.empty() || anonymous_) {
    std::error_code ec;
    const std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
    std::string name = (ec ? std::filesystem::path("/tmp") : dir) / "hierslam-keyframes-XXXXXX";
    fd_ = ::mkstemp(name.data());
    if (fd_ < 0) throw Error(name + ": cannot create a temporary keyframe spill file (" + errno_text() + ")");
    ::unlink(name.c_str());  // gone with the process, however it ends
    spill_path_ = name;
    anonymous_ = true;
  } else {
    fd_ = ::open(spill_path_.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) throw Error(spill_path_ + ": cannot create the keyframe spill file (" + errno_text() + ")");
  }
  file_bytes_ = 0;
}

void KeyframeStore::close_spill_file() {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
  if (!anonymous_) ::unlink(spill_path_.c_str());
}

void KeyframeStore::add(Keyframe keyframe) {
  Entry e;
  e.pose = keyframe.pose();
  e.color = keyframe.color.size();
  e.depth = keyframe.depth.size();
  e.labels = keyframe.labels.size();
  memory_bytes_ += keyframe.bytes();
  e.pixels = std::make_shared<const Keyframe>(std::move(keyframe));
  entries_.push_back(std::move(e));
  if (budget_bytes_ == 0) return;
  while (memory_bytes_ > budget_bytes_ && first_in_memory_ < entries_.size()) spill_oldest();
}

void KeyframeStore::truncate(size_t count) {
  while (entries_.size() > count) {
    const Entry& e = entries_.back();
    const size_t bytes = e.color + (e.depth + e.labels) * 4;  // uint8 colour, float depth, int32 labels
    if (e.pixels) {
      memory_bytes_ -= bytes;
    } else {  // spilled oldest first: its record is the last one in the file that stays in use
      spilled_bytes_ -= bytes;
      file_bytes_ = e.offset;
    }
    entries_.pop_back();
  }
  first_in_memory_ = std::min(first_in_memory_, entries_.size());
}

void KeyframeStore::spill_oldest() {
  Entry& e = entries_[first_in_memory_];
  const Keyframe& k = *e.pixels;
  if (fd_ < 0) open_spill_file();
  RecordHeader h{};
  std::memcpy(h.magic, kRecordMagic, sizeof h.magic);
  h.index = k.index;
  h.color = e.color, h.depth = e.depth, h.labels = e.labels;
  Checksum sum;
  sum.add(k.color.data(), k.color.size());
  sum.add(k.depth.data(), k.depth.size() * sizeof(float));
  sum.add(k.labels.data(), k.labels.size() * sizeof(int32_t));
  h.checksum = sum.h;
  uint64_t at = file_bytes_;
  const bool ok = write_at(fd_, &h, sizeof h, at) &&
                  write_at(fd_, k.color.data(), k.color.size(), at + sizeof h) &&
                  write_at(fd_, k.depth.data(), k.depth.size() * sizeof(float), at + sizeof h + k.color.size()) &&
                  write_at(fd_, k.labels.data(), k.labels.size() * sizeof(int32_t),
                           at + sizeof h + k.color.size() + k.depth.size() * sizeof(float));
  if (!ok)
    throw Error(spill_path_ + ": writing keyframe " + std::to_string(k.index) +
                " to the keyframe spill file failed (" + errno_text() + ")");
  const size_t bytes = k.bytes();
  e.offset = at;
  file_bytes_ = at + sizeof h + bytes;
  memory_bytes_ -= bytes;
  spilled_bytes_ += bytes;
  e.pixels.reset();
  ++first_in_memory_;
}

std::vector<KeyframePose> KeyframeStore::poses(size_t count) const {
  std::vector<KeyframePose> out;
  out.reserve(count);
  for (size_t i = 0; i < count && i < entries_.size(); ++i) out.push_back(entries_[i].pose);
  return out;
}

void KeyframeStore::corrupt(size_t i, const std::string& what) const {
  throw Error(spill_path_ + ": corrupt keyframe spill file: the record of keyframe " +
              std::to_string(entries_[i].pose.index) + " (at byte " + std::to_string(entries_[i].offset) +
              ") " + what);
}

std::shared_ptr<const Keyframe> KeyframeStore::get(size_t i) const {
  if (i >= entries_.size())
    throw Error("KeyframeStore::get: keyframe " + std::to_string(i) + " of " + std::to_string(entries_.size()));
  const Entry& e = entries_[i];
  if (e.pixels) return e.pixels;
  RecordHeader h{};
  const auto short_read = [&](ssize_t got, size_t want) {
    if (got < 0) throw Error(spill_path_ + ": reading the keyframe spill file failed (" + errno_text() + ")");
    if (size_t(got) < want) corrupt(i, "ends early: the file is cut short");
  };
  short_read(read_at(fd_, &h, sizeof h, e.offset), sizeof h);
  if (std::memcmp(h.magic, kRecordMagic, sizeof h.magic) != 0) corrupt(i, "has no record marker");
  if (h.index != e.pose.index || h.color != e.color || h.depth != e.depth || h.labels != e.labels)
    corrupt(i, "holds another keyframe or other image sizes");
  auto k = std::make_shared<Keyframe>();
  k->index = e.pose.index;
  k->world_to_camera = e.pose.world_to_camera;
  k->intrinsics = e.pose.intrinsics;
  k->color.resize(e.color);
  k->depth.resize(e.depth);
  k->labels.resize(e.labels);
  uint64_t at = e.offset + sizeof h;
  short_read(read_at(fd_, k->color.data(), k->color.size(), at), k->color.size());
  at += k->color.size();
  short_read(read_at(fd_, k->depth.data(), k->depth.size() * sizeof(float), at), k->depth.size() * sizeof(float));
  at += k->depth.size() * sizeof(float);
  short_read(read_at(fd_, k->labels.data(), k->labels.size() * sizeof(int32_t), at),
             k->labels.size() * sizeof(int32_t));
  Checksum sum;
  sum.add(k->color.data(), k->color.size());
  sum.add(k->depth.data(), k->depth.size() * sizeof(float));
  sum.add(k->labels.data(), k->labels.size() * sizeof(int32_t));
  if (sum.h != h.checksum) corrupt(i, "fails its checksum: the file was changed or damaged");
  return k;
}

KeyframeStore KeyframeStore::staging() const {
  return KeyframeStore(budget_bytes_, spill_path_.empty() || anonymous_ ? "" : spill_path_ + ".loading");
}

void KeyframeStore::take_over(KeyframeStore&& other) {
  if (other.budget_bytes_ != budget_bytes_)
    throw Error("KeyframeStore::take_over: the stores have different budgets");
  bool replaced = false;  // other's file now has our name (ours is gone from the folder)
  if (other.fd_ >= 0) {
    if (other.anonymous_ || spill_path_.empty() || anonymous_) {
      close_spill_file();
      spill_path_ = other.spill_path_;
      anonymous_ = other.anonymous_;
    } else {
      // Keep this store's file name: other's file takes its place (renamed first, so that a
      // failure leaves this store as it was; open descriptors stay valid across a rename).
      std::error_code ec;
      std::filesystem::rename(other.spill_path_, spill_path_, ec);
      if (ec)
        throw Error(other.spill_path_ + ": cannot rename the keyframe spill file to " + spill_path_ + " (" +
                    ec.message() + ")");
      replaced = true;
    }
  }
  if (replaced) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  } else {
    close_spill_file();
  }
  fd_ = std::exchange(other.fd_, -1);
  file_bytes_ = other.file_bytes_;
  entries_ = std::move(other.entries_);
  first_in_memory_ = other.first_in_memory_;
  memory_bytes_ = other.memory_bytes_;
  spilled_bytes_ = other.spilled_bytes_;
  other.entries_.clear();
  other.first_in_memory_ = other.memory_bytes_ = other.spilled_bytes_ = 0;
}

}  // namespace hierslam::slam
