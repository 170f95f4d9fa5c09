// The semantic losses (float maths), the reference schedule, and the per-iteration trainer.
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <algorithm>
#include <string>
#include <utility>

#include "semantics/semantic_loss_kernel.h"

namespace hierslam {

int semantic_switch_iteration(int mapping_iterations) {
  if (mapping_iterations < 1)
    throw Error("semantic_switch_iteration: mapping_iterations must be >= 1, got " +
                std::to_string(mapping_iterations));
  // round(14 / 60 * n), half up, in integers: the reference switches at index 14 of 60.
  return static_cast<int>((14LL * mapping_iterations + 30) / 60);
}

SemanticLossWeights semantic_loss_weights(int iteration, int mapping_iterations) {
  SemanticLossWeights w;
  w.inter = 1.0;
  w.cross = iteration >= semantic_switch_iteration(mapping_iterations) ? 5.0 : 0.0;
  return w;
}

ImageI32 semantic_targets(const ClassTree& tree, const ImageI32& labels,
                          const SemanticLossOptions& options, const ImageU8* mask, size_t* counted) {
  if (labels.channels != 1) throw Error("semantic_targets: the label image must be W x H x 1");
  if (mask && (mask->width != labels.width || mask->height != labels.height || mask->channels != 1))
    throw Error("semantic_targets: the mask must be W x H x 1 like the label image");
  ImageI32 target(labels.width, labels.height, 1);
  const int void_index = options.ignore_void ? tree.class_index(0) : -1;
  size_t n = 0;
  for (size_t p = 0; p < labels.data.size(); ++p) {
    int k = tree.class_index(labels.data[p]);
    if (k == void_index || (mask && mask->data[p] == 0)) k = -1;
    target.data[p] = k;
    n += k >= 0;
  }
  if (counted) *counted = n;
  return target;
}

SemanticLossValue semantic_loss(const ClassTree& tree, const LinearHead& head, const ImageF& semantics,
                                const ImageI32& labels, SemanticLossWeights weights,
                                const SemanticLossOptions& options, const ImageU8* mask,
                                ImageF* grad_semantics, LinearHead::Gradient* grad_head) {
  return semantics_detail::semantic_loss_impl<float>(tree, head, semantics, labels, weights, options, mask,
                                                     grad_semantics, grad_head);
}

SemanticTrainer::SemanticTrainer(ClassTree tree, const Settings& settings)
    : tree_(std::move(tree)), settings_(settings) {
  if (tree_.dims() == 0) throw Error("SemanticTrainer: the tree is empty (D = 0)");
  semantic_switch_iteration(settings_.mapping_iterations);  // validates the count
  head_ = LinearHead(tree_.dims(), tree_.num_classes(), settings_.seed);
  if (settings_.head_from_codes > 0) {
    std::vector<float>& p = head_.parameters();
    std::fill(p.begin(), p.end(), 0.f);
    for (int k = 0; k < tree_.num_classes(); ++k) {
      const std::vector<float> code = tree_.encode(tree_.classes()[size_t(k)].id);
      for (int d = 0; d < tree_.dims(); ++d)
        p[size_t(k) * size_t(tree_.dims()) + size_t(d)] = float(settings_.head_from_codes) * code[size_t(d)];
    }
  }
  head_.set_learning_rate(settings_.head_learning_rate);
}

SemanticLossWeights SemanticTrainer::iteration_weights(int iteration, double scale) const {
  SemanticLossWeights w = semantic_loss_weights(iteration, settings_.mapping_iterations);
  w.inter *= scale;
  w.cross *= scale;
  return w;
}

void SemanticTrainer::step_head(const SemanticLossWeights& weights, size_t pixels,
                                const LinearHead::Gradient& grad_head) {
  // F is updated after its gradient (and dL/dH) were taken with the current parameters.
  if (weights.cross != 0 && pixels > 0) head_.adam_step(grad_head);
}

SemanticLossValue SemanticTrainer::mapping_iteration(int iteration, const ImageF& semantics,
                                                     const ImageI32& labels, double scale,
                                                     ImageF* grad_semantics, const ImageU8* mask) {
  const SemanticLossWeights w = iteration_weights(iteration, scale);
  LinearHead::Gradient grad_head;
  SemanticLossValue value = semantic_loss(tree_, head_, semantics, labels, w, settings_.loss, mask,
                                          grad_semantics, w.cross != 0 ? &grad_head : nullptr);
  step_head(w, value.pixels, grad_head);
  return value;
}

}  // namespace hierslam
