// A deterministic colour per id for semantic renders.
#include <hierslam/semantics.h>

#include <cmath>
#include <cstddef>

namespace hierslam {

void palette_color(int id, float rgb[3]) {
  // Hue steps by the golden ratio conjugate (neighbouring ids far apart on the wheel);
  // saturation and value cycle through 3 and 2 steps so that ids with close hues still differ.
  const double golden = 0.6180339887498949;
  const double hue = std::fmod(0.13 + golden * double(id < 0 ? 0 : id), 1.0) * 6.0;
  const double s = 0.9 - 0.2 * double(id % 3);
  const double v = 1.0 - 0.25 * double((id / 3) % 2);
  const int sector = static_cast<int>(hue) % 6;
  const double f = hue - std::floor(hue);
  const double p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r = 0, g = 0, b = 0;
  switch (sector) {  // HSV to RGB
    case 0: r = v; g = t; b = p; break;
    case 1: r = q; g = v; b = p; break;
    case 2: r = p; g = v; b = t; break;
    case 3: r = p; g = q; b = v; break;
    case 4: r = t; g = p; b = v; break;
    default: r = v; g = p; b = q; break;
  }
  rgb[0] = static_cast<float>(r);
  rgb[1] = static_cast<float>(g);
  rgb[2] = static_cast<float>(b);
}

ImageF colorize(const ImageI32& ids, bool void_black) {
  ImageF out(ids.width, ids.height, 3, 0.0f);
  const long long P = static_cast<long long>(ids.pixels());
#pragma omp parallel for schedule(static)
  for (long long p = 0; p < P; ++p) {
    const int id = ids.data[static_cast<size_t>(p) * ids.channels];
    if (id < 0 || (void_black && id == 0)) continue;
    palette_color(id, out.data.data() + static_cast<size_t>(p) * 3);
  }
  return out;
}

}  // namespace hierslam
