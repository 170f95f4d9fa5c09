// The hierarchical semantic term (semantic_term.h).
#include "train/semantic_term.h"

#include <algorithm>
#include <string>

#include <hierslam/error.h>

#include "raster/semantic_pixels.h"

namespace hierslam::train {

ImageU8 sampled_pixel_mask(int width, int height, int pixels, uint64_t seed, int iteration) {
  const raster::SemanticPixelSet set = raster::SemanticPixelSet::of({pixels, seed, iteration}, width, height);
  if (set.every_pixel()) return ImageU8(width, height, 1, 1);
  ImageU8 mask(width, height, 1, 0);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; x += HS_TILE_SIZE)  // a tile's row at a time
      if (set.contains_tile(uint32_t(y / HS_TILE_SIZE) * set.tiles_x + uint32_t(x / HS_TILE_SIZE)))
        std::fill_n(&mask.at(x, y), std::min(HS_TILE_SIZE, width - x), uint8_t(1));
  return mask;
}

HierarchicalSemanticTerm::HierarchicalSemanticTerm(SemanticTrainer& trainer,
                                                   const std::vector<const ImageI32*>& labels, double weight,
                                                   int pixels, uint64_t seed, int every)
    : trainer_(trainer), labels_(labels), weight_(weight), pixels_(pixels), seed_(seed), every_(every),
      tables_(SemanticLossTables::of(trainer.tree())) {
  if (pixels < 0) throw Error("semantic term: semantic_pixels must be >= 0, got " + std::to_string(pixels));
  if (every < 1) throw Error("semantic term: semantic_every must be >= 1, got " + std::to_string(every));
}

bool HierarchicalSemanticTerm::applies_to(int view) const {
  return view >= 0 && size_t(view) < labels_.size() && labels_[size_t(view)] && !labels_[size_t(view)]->empty();
}

double HierarchicalSemanticTerm::host_loss(int iteration, int view, const ImageF& rendered, ImageF* grad) {
  if (!applies_to(view)) throw Error("semantic term: view " + std::to_string(view) + " has no labels");
  const ImageI32& labels = *labels_[size_t(view)];
  if (pixels_ == 0) return trainer_.mapping_iteration(iteration, rendered, labels, weight_, grad).total;
  const ImageU8 mask = sampled_pixel_mask(labels.width, labels.height, pixels_, seed_, iteration);
  return trainer_.mapping_iteration(iteration, rendered, labels, weight_, grad, &mask).total;
}

ImageI32 HierarchicalSemanticTerm::targets(int view, size_t* counted) const {
  if (!applies_to(view)) throw Error("semantic term: view " + std::to_string(view) + " has no labels");
  size_t n = 0;
  ImageI32 t = semantic_targets(trainer_.tree(), *labels_[size_t(view)], trainer_.settings().loss, nullptr, &n);
  if (counted) *counted = n;
  return t;
}

SemanticLossWeights HierarchicalSemanticTerm::weights(int iteration) const {
  return trainer_.iteration_weights(iteration, weight_);
}

const float* HierarchicalSemanticTerm::head() const { return trainer_.head().parameters().data(); }

double HierarchicalSemanticTerm::step(int iteration, const SemanticTermResult& result) {
  const SemanticLossWeights w = weights(iteration);
  if (w.cross != 0) {
    const size_t KD = size_t(trainer_.head().classes()) * size_t(trainer_.head().dims());
    if (result.head_grad.size() != KD + size_t(trainer_.head().classes()))
      throw Error("semantic term: F's gradient has " + std::to_string(result.head_grad.size()) +
                  " values, F has " + std::to_string(KD + size_t(trainer_.head().classes())));
    LinearHead::Gradient grad;
    grad.weights.assign(result.head_grad.begin(), result.head_grad.begin() + std::ptrdiff_t(KD));
    grad.bias.assign(result.head_grad.begin() + std::ptrdiff_t(KD), result.head_grad.end());
    trainer_.step_head(w, result.pixels, grad);
  }
  return w.inter * result.inter + w.cross * result.cross;
}

}  // namespace hierslam::train
