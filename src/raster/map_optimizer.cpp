// MapOptimizer's defaults for optimizers that leave the semantic loss to their caller.
#include <hierslam/error.h>
#include <hierslam/rasterizer.h>

namespace hierslam {
namespace {

[[noreturn]] void no_semantic_loss(const char* what) {
  throw Error(std::string("map optimizer: ") + what +
              ": this optimizer does not compute the semantic loss (computes_semantic_loss() is "
              "false); pass a SemanticLossFn to iterate() instead");
}

}  // namespace

void MapOptimizer::set_semantic_loss(const SemanticLossTables&) { no_semantic_loss("set_semantic_loss"); }

void MapOptimizer::set_view_targets(int, const ImageI32&, size_t) { no_semantic_loss("set_view_targets"); }

double MapOptimizer::iterate_with_semantics(int, const SemanticTerm&, SemanticTermResult*) {
  no_semantic_loss("iterate_with_semantics");
}

}  // namespace hierslam
