// Which frames the image metrics are computed on.
#include <hierslam/error.h>
#include <hierslam/evaluation.h>

namespace hierslam {

bool is_eval_frame(size_t t, size_t every) {
  if (every == 0) throw Error("is_eval_frame: `every` must be >= 1");
  return t == 0 || (t + 1) % every == 0;
}

std::vector<size_t> eval_frame_indices(size_t num_frames, size_t every) {
  std::vector<size_t> frames;
  for (size_t t = 0; t < num_frames; ++t)
    if (is_eval_frame(t, every)) frames.push_back(t);
  return frames;
}

}  // namespace hierslam
