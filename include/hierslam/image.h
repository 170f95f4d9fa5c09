#pragma once
// A plain interleaved image: row-major, `channels` values per pixel.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hierslam {

template <typename T>
struct Image {
  int width = 0, height = 0, channels = 0;
  std::vector<T> data;

  Image() = default;
  Image(int w, int h, int c, T fill = T()) : width(w), height(h), channels(c),
      data(static_cast<size_t>(w) * h * c, fill) {}

  bool empty() const { return data.empty(); }
  size_t pixels() const { return static_cast<size_t>(width) * height; }
  T& at(int x, int y, int c = 0) { return data[(static_cast<size_t>(y) * width + x) * channels + c]; }
  const T& at(int x, int y, int c = 0) const {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  T* row(int y) { return data.data() + static_cast<size_t>(y) * width * channels; }
  const T* row(int y) const { return data.data() + static_cast<size_t>(y) * width * channels; }
};

using ImageF = Image<float>;
using ImageU8 = Image<uint8_t>;
using ImageI32 = Image<int32_t>;

}  // namespace hierslam
