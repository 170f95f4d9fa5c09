// Prediction from a rendered semantic image: per-level decoded nodes, F's labels, leaf labels.
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <algorithm>
#include <memory>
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

void check_head(const ClassTree& tree, const LinearHead& head, const char* who) {
  if (head.dims() != tree.dims() || head.classes() != tree.num_classes())
    throw Error(std::string(who) + ": the head maps " + std::to_string(head.dims()) + " -> " +
                std::to_string(head.classes()) + ", tree '" + tree.name() + "' needs " +
                std::to_string(tree.dims()) + " -> " + std::to_string(tree.num_classes()));
}

// F's logits b + sum_d W[.][d] h[d] (LinearHead::apply's order) of one pixel at a time, along K
// through W^T (D x K).
class HeadLogits {
 public:
  explicit HeadLogits(const LinearHead& head)
      : head_(head), D_(head.dims()), K_(head.classes()), wt_(static_cast<size_t>(D_) * K_) {
    for (int k = 0; k < K_; ++k)
      for (int d = 0; d < D_; ++d) wt_[static_cast<size_t>(d) * K_ + k] = head.weights()[static_cast<size_t>(k) * D_ + d];
  }
  void of(const float* h, float* logits) const {
    std::copy(head_.bias(), head_.bias() + K_, logits);
    for (int d = 0; d < D_; ++d) {
      const float hd = h[d];
      const float* w = wt_.data() + static_cast<size_t>(d) * K_;
      for (int k = 0; k < K_; ++k) logits[k] += hd * w[k];
    }
  }

 private:
  const LinearHead& head_;
  int D_, K_;
  std::vector<float> wt_;
};

}  // namespace

std::vector<ImageI32> predict_levels(const ClassTree& tree, const ImageF& semantics, TreeDecoder decoder,
                                     const LinearHead* head) {
  check_semantics(tree, semantics, "predict_levels");
  if (decoder == TreeDecoder::PathWithHead) {
    if (!head) throw Error("predict_levels: the path_head decoder needs the head F");
    check_head(tree, *head, "predict_levels");
  }
  const int L = tree.num_levels(), D = tree.dims();
  std::vector<ImageI32> out(L, ImageI32(semantics.width, semantics.height, 1));
  const long long P = static_cast<long long>(semantics.pixels());
  const std::unique_ptr<HeadLogits> logits_of =
      decoder == TreeDecoder::PathWithHead ? std::make_unique<HeadLogits>(*head) : nullptr;
#pragma omp parallel
  {
    std::vector<int> nodes(L);
    std::vector<float> logits(logits_of ? size_t(tree.num_classes()) : 0);
#pragma omp for schedule(static)
    for (long long p = 0; p < P; ++p) {
      const float* h = semantics.data.data() + static_cast<size_t>(p) * D;
      if (logits_of) {
        logits_of->of(h, logits.data());
        tree.decode_path(h, logits.data(), nodes.data());
      } else {
        tree.decode(h, nodes.data(), decoder);
      }
      for (int l = 0; l < L; ++l) out[l].data[p] = nodes[l];
    }
  }
  return out;
}

ImageI32 predict_classes(const ClassTree& tree, const LinearHead& head, const ImageF& semantics) {
  check_semantics(tree, semantics, "predict_classes");
  check_head(tree, head, "predict_classes");
  const int K = tree.num_classes(), D = tree.dims();
  ImageI32 out(semantics.width, semantics.height, 1);
  const long long P = static_cast<long long>(semantics.pixels());
  const HeadLogits logits_of(head);
#pragma omp parallel
  {
    std::vector<float> logits(K);
#pragma omp for schedule(static)
    for (long long p = 0; p < P; ++p) {
      logits_of.of(semantics.data.data() + static_cast<size_t>(p) * D, logits.data());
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
