// Prediction from a rendered semantic image: per-level decoded nodes, F's labels, leaf labels.
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <algorithm>
#include <string>
#include <vector>

namespace hierslam {

namespace {

void check_semantics(const ClassTree& tree, const ImageF& semantics, const char* who) {
  if (tree.dims() == 0) throw Error(std::string(who) + ": the tree is empty (D = 0)");
  if (semantics.channels != tree.dims())
    throw Error(std::string(who) + ": the semantic image has " + std::to_string(semantics.channels) +
                " channels, tree '" + tree.name() + "' needs D = " + std::to_string(tree.dims()));
}

}  // namespace

std::vector<ImageI32> predict_levels(const ClassTree& tree, const ImageF& semantics, TreeDecoder decoder) {
  check_semantics(tree, semantics, "predict_levels");
  const int L = tree.num_levels(), D = tree.dims();
  std::vector<ImageI32> out(L, ImageI32(semantics.width, semantics.height, 1));
  const long long P = static_cast<long long>(semantics.pixels());
#pragma omp parallel
  {
    std::vector<int> nodes(L);
#pragma omp for schedule(static)
    for (long long p = 0; p < P; ++p) {
      tree.decode(semantics.data.data() + static_cast<size_t>(p) * D, nodes.data(), decoder);
      for (int l = 0; l < L; ++l) out[l].data[p] = nodes[l];
    }
  }
  return out;
}

ImageI32 predict_classes(const ClassTree& tree, const LinearHead& head, const ImageF& semantics) {
  check_semantics(tree, semantics, "predict_classes");
  if (head.dims() != tree.dims() || head.classes() != tree.num_classes())
    throw Error("predict_classes: the head maps " + std::to_string(head.dims()) + " -> " +
                std::to_string(head.classes()) + ", tree '" + tree.name() + "' needs " +
                std::to_string(tree.dims()) + " -> " + std::to_string(tree.num_classes()));
  const int D = tree.dims(), K = tree.num_classes();
  ImageI32 out(semantics.width, semantics.height, 1);
  const long long P = static_cast<long long>(semantics.pixels());
  // W^T (D x K): the logits b + sum_d W[.][d] h[d] (LinearHead::apply's order) along K.
  std::vector<float> wt(static_cast<size_t>(D) * K);
  for (int k = 0; k < K; ++k)
    for (int d = 0; d < D; ++d) wt[static_cast<size_t>(d) * K + k] = head.weights()[static_cast<size_t>(k) * D + d];
#pragma omp parallel
  {
    std::vector<float> logits(K);
#pragma omp for schedule(static)
    for (long long p = 0; p < P; ++p) {
      const float* h = semantics.data.data() + static_cast<size_t>(p) * D;
      std::copy(head.bias(), head.bias() + K, logits.begin());
      for (int d = 0; d < D; ++d) {
        const float hd = h[d];
        const float* w = wt.data() + static_cast<size_t>(d) * K;
        for (int k = 0; k < K; ++k) logits[k] += hd * w[k];
      }
      // softmax is monotonic: its argmax is the logits' argmax.
      int best = 0;
      for (int k = 1; k < K; ++k)
        if (logits[k] > logits[best]) best = k;
      out.data[p] = tree.classes()[best].id;
    }
  }
  return out;
}

ImageI32 predict_leaf_classes(const ClassTree& tree, const ImageF& semantics) {
  check_semantics(tree, semantics, "predict_leaf_classes");
  const int L = tree.num_levels(), D = tree.dims();
  ImageI32 out(semantics.width, semantics.height, 1);
  const long long P = static_cast<long long>(semantics.pixels());
#pragma omp parallel
  {
    std::vector<int> nodes(L);
#pragma omp for schedule(static)
    for (long long p = 0; p < P; ++p) {
      tree.decode(semantics.data.data() + static_cast<size_t>(p) * D, nodes.data());
      out.data[p] = tree.leaf_class(nodes[L - 1]);
    }
  }
  return out;
}

}  // namespace hierslam
