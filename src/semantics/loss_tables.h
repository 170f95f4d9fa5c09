#pragma once
// A class tree as the hierarchical semantic loss indexes it: the embedding's level blocks and
// each class's target within them. One builder for the host kernel (semantic_loss_kernel.h)
// and the device's tables (train::SemanticLossTables, uploaded by train/vulkan/semantic_loss).
#include <cstdint>
#include <vector>

#include <hierslam/semantics.h>

namespace hierslam::semantics {

struct TreeLossTables {
  int dims = 0;                       ///< D
  int classes = 0;                    ///< K
  int levels = 0;                     ///< L
  std::vector<int32_t> level_offset;  ///< per level: the first channel of its block
  std::vector<int32_t> level_size;    ///< per level: the channels of its block
  std::vector<int32_t> class_code;    ///< K x L: class k's target (sibling index) within each block

  static TreeLossTables of(const ClassTree& tree) {
    TreeLossTables t;
    t.dims = tree.dims();
    t.classes = tree.num_classes();
    t.levels = tree.num_levels();
    for (int l = 0; l < t.levels; ++l) {
      t.level_offset.push_back(tree.level_offset(l));
      t.level_size.push_back(tree.level_size(l));
    }
    t.class_code.reserve(size_t(t.classes) * size_t(t.levels));
    for (int k = 0; k < t.classes; ++k)
      for (int c : tree.class_code(k)) t.class_code.push_back(c);
    return t;
  }
};

}  // namespace hierslam::semantics
