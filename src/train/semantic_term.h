#pragma once
// The semantic part of the mapping loss, a strategy a map optimizer is given at construction
// (MapOptimizerSetup::semantic). Every optimizer can use its host form: the loss and its
// gradient on the rendered semantic channels. The hierarchical loss of a class tree also has a
// tree form, the inputs for an optimizer that computes that loss itself (the Vulkan one, on the
// device): the tree's tables, each view's class targets, the weights and F, and F's step on the
// gradient the optimizer hands back.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <hierslam/image.h>
#include <hierslam/rasterizer.h>
#include <hierslam/semantics.h>

#include "semantics/loss_tables.h"

namespace hierslam::train {

/// What an optimizer needs of a class tree to compute the hierarchical semantic loss itself
/// (SemanticLossTables::of(tree)): the host kernel's tables.
using SemanticLossTables = semantics::TreeLossTables;

/// What an optimizer that computed the hierarchical loss hands back.
struct SemanticTermResult {
  double inter = 0, cross = 0;   ///< the unweighted means (SemanticLossValue's)
  size_t pixels = 0;             ///< the view's counted pixels
  std::vector<float> head_grad;  ///< dL/dW (K x D) then dL/db (K), when the cross weight is on
};

class TreeLossForm;

class SemanticTerm {
 public:
  virtual ~SemanticTerm() = default;
  /// Whether the term has a loss on view `view` (a view without labels has none).
  virtual bool applies_to(int view) const = 0;
  /// The host form: in iteration `iteration` (counted from 0 within the mapping step), the
  /// term's loss on view `view`'s rendered channels (W x H x D), dL/d(rendered) into `grad`.
  virtual double host_loss(int iteration, int view, const ImageF& rendered, ImageF* grad) = 0;
  /// The pixels iteration `iteration`'s loss reads (every pixel by default): the optimizer
  /// renders the semantic channels there alone (RasterSettings::semantic_pixels).
  virtual SemanticPixelSample pixel_sample(int iteration) const {
    (void)iteration;
    return {};
  }
  /// Whether iteration `iteration` has the term at all (every one by default). In the others
  /// the optimizer renders no semantic channels and steps neither the embeddings nor F.
  virtual bool active(int iteration) const {
    (void)iteration;
    return true;
  }
  /// The tree form, when the term is the hierarchical loss of a tree (null otherwise: an
  /// optimizer then uses the host form).
  virtual TreeLossForm* tree_form() { return nullptr; }
};

class TreeLossForm {
 public:
  virtual ~TreeLossForm() = default;
  virtual const SemanticLossTables& tables() const = 0;
  /// View `view`'s per-pixel class indices (-1 = not counted; semantics.h's semantic_targets)
  /// and in `counted` how many are counted, made on each call (an optimizer asks once a view).
  virtual ImageI32 targets(int view, size_t* counted) const = 0;
  /// The weights of iteration `iteration` (the mapping's semantic weight included).
  virtual SemanticLossWeights weights(int iteration) const = 0;
  /// F's parameters, K x D weights (row k = class k) then K biases.
  virtual const float* head() const = 0;
  /// After the optimizer computed iteration `iteration`'s loss with weights(iteration): F's
  /// step on result.head_grad; returns the term's loss (inter * L_inter + cross * L_cross).
  virtual double step(int iteration, const SemanticTermResult& result) = 0;
};

/// Iteration `iteration`'s random pixel set of a W x H view as an image: about `pixels` of them
/// (1), the rest 0; every pixel when `pixels` is 0 or covers the view. Each pixel is drawn on
/// its own from a hash of (seed, iteration, pixel index) (raster/semantic_pixels.h), so the set
/// needs no state and every backend draws the same one.
ImageU8 sampled_pixel_mask(int width, int height, int pixels, uint64_t seed, int iteration);

/// The hierarchical semantic loss of `trainer` (its tree, schedule and F) on the views' labels
/// (label images of class ids, one per view in add_view order; empty = no term on that view),
/// scaled by the mapping's semantic `weight`. `trainer` and `labels` must outlive it.
/// With `pixels` > 0 the loss of an iteration counts only sampled_pixel_mask(..., pixels, seed,
/// iteration)'s pixels (pixel_sample(iteration)); with `every` > 1 only iterations 0, every,
/// 2 every, ... have the term (active()).
class HierarchicalSemanticTerm final : public SemanticTerm, public TreeLossForm {
 public:
  HierarchicalSemanticTerm(SemanticTrainer& trainer, const std::vector<const ImageI32*>& labels, double weight,
                           int pixels = 0, uint64_t seed = 0, int every = 1);

  bool applies_to(int view) const override;
  double host_loss(int iteration, int view, const ImageF& rendered, ImageF* grad) override;
  SemanticPixelSample pixel_sample(int iteration) const override { return {pixels_, seed_, iteration}; }
  bool active(int iteration) const override { return iteration % every_ == 0; }
  TreeLossForm* tree_form() override { return this; }

  const SemanticLossTables& tables() const override { return tables_; }
  ImageI32 targets(int view, size_t* counted) const override;
  SemanticLossWeights weights(int iteration) const override;
  const float* head() const override;
  double step(int iteration, const SemanticTermResult& result) override;

 private:
  SemanticTrainer& trainer_;
  std::vector<const ImageI32*> labels_;
  double weight_;
  int pixels_;     // semantic pixels per iteration; 0: every pixel
  uint64_t seed_;  // of the pixel sets
  int every_;      // the term on every every_-th iteration
  SemanticLossTables tables_;
};

}  // namespace hierslam::train
