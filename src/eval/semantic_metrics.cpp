// mIoU per frame and over frames.
#include <hierslam/error.h>
#include <hierslam/evaluation.h>

#include <map>
#include <string>

namespace hierslam {

double frame_miou(const ImageI32& ground_truth, const ImageI32& prediction) {
  if (ground_truth.width != prediction.width || ground_truth.height != prediction.height ||
      ground_truth.channels != 1 || prediction.channels != 1 || ground_truth.empty())
    throw Error("frame_miou: label images must be non-empty, W x H x 1 and of one size, got " +
                std::to_string(ground_truth.width) + "x" + std::to_string(ground_truth.height) +
                "x" + std::to_string(ground_truth.channels) + " and " +
                std::to_string(prediction.width) + "x" + std::to_string(prediction.height) +
                "x" + std::to_string(prediction.channels));
  // Per class id: pixels labelled c in the ground truth, in the prediction, and in both.
  struct Counts {
    size_t gt = 0, pred = 0, both = 0;
  };
  std::map<int32_t, Counts> classes;  // ordered: a fixed summation order
  for (size_t p = 0; p < ground_truth.data.size(); ++p) {
    const int32_t g = ground_truth.data[p], q = prediction.data[p];
    ++classes[g].gt;
    ++classes[q].pred;
    if (g == q) ++classes[g].both;
  }
  // IoU_c = |both| / |gt or pred| = both / (gt + pred - both); every class listed has a union > 0.
  double sum = 0;
  for (const auto& [id, n] : classes)
    sum += double(n.both) / double(n.gt + n.pred - n.both);
  return sum / classes.size();
}

double mean_iou(const std::vector<ImageI32>& ground_truth,
                const std::vector<ImageI32>& prediction) {
  if (ground_truth.size() != prediction.size())
    throw Error("mean_iou: " + std::to_string(ground_truth.size()) + " ground-truth frames but " +
                std::to_string(prediction.size()) + " predicted frames");
  if (ground_truth.empty()) throw Error("mean_iou: no frames");
  double sum = 0;
  for (size_t k = 0; k < ground_truth.size(); ++k) sum += frame_miou(ground_truth[k], prediction[k]);
  return sum / ground_truth.size();
}

}  // namespace hierslam
