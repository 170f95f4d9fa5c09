// The hierarchical semantic term (semantic_term.h).
#include "train/semantic_term.h"

#include <string>

#include <hierslam/error.h>

namespace hierslam::train {

SemanticLossTables SemanticLossTables::of(const ClassTree& tree) {
  SemanticLossTables t;
  t.dims = tree.dims();
  t.classes = tree.num_classes();
  for (int l = 0; l < tree.num_levels(); ++l) {
    t.level_offset.push_back(tree.level_offset(l));
    t.level_size.push_back(tree.level_size(l));
  }
  t.class_code.reserve(size_t(t.classes) * size_t(tree.num_levels()));
  for (int k = 0; k < t.classes; ++k)
    for (int c : tree.class_code(k)) t.class_code.push_back(c);
  return t;
}

HierarchicalSemanticTerm::HierarchicalSemanticTerm(SemanticTrainer& trainer,
                                                   const std::vector<const ImageI32*>& labels, double weight)
    : trainer_(trainer), labels_(labels), weight_(weight), tables_(SemanticLossTables::of(trainer.tree())),
      targets_(labels.size()), counted_(labels.size(), 0), made_(labels.size(), false) {}

bool HierarchicalSemanticTerm::applies_to(int view) const {
  return view >= 0 && size_t(view) < labels_.size() && labels_[size_t(view)] && !labels_[size_t(view)]->empty();
}

double HierarchicalSemanticTerm::host_loss(int iteration, int view, const ImageF& rendered, ImageF* grad) {
  if (!applies_to(view)) throw Error("semantic term: view " + std::to_string(view) + " has no labels");
  return trainer_.mapping_iteration(iteration, rendered, *labels_[size_t(view)], weight_, grad).total;
}

const ImageI32& HierarchicalSemanticTerm::targets(int view, size_t* counted) const {
  if (!applies_to(view)) throw Error("semantic term: view " + std::to_string(view) + " has no labels");
  const size_t v = size_t(view);
  if (!made_[v]) {
    targets_[v] = semantic_targets(trainer_.tree(), *labels_[v], trainer_.settings().loss, nullptr, &counted_[v]);
    made_[v] = true;
  }
  if (counted) *counted = counted_[v];
  return targets_[v];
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
