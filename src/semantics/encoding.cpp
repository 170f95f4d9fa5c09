// The tree coding: per-level sibling-index codes, one-hot targets, top-down decoding and the
// per-level ground truth derived from a label image.
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <limits>
#include <string>
#include <vector>

namespace hierslam {

namespace {

// The child of `parent` (a node position, or the CSR entry of the top nodes) with the largest
// score(position), and that score in *best_score. Strict: ties keep the lower index and NaN
// never wins (all NaN: the first child, at -inf).
template <class Score>
int best_child_of(const std::vector<int>& first_child, const std::vector<int>& child_list, int parent,
                  const Score& score, double* best_score) {
  int best = child_list[first_child[parent]];
  double best_value = -std::numeric_limits<double>::infinity();
  for (int c = first_child[parent]; c < first_child[parent + 1]; ++c) {
    const double v = score(child_list[c]);
    if (v > best_value) {
      best_value = v;
      best = child_list[c];
    }
  }
  *best_score = best_value;
  return best;
}

}  // namespace

std::vector<int> ClassTree::class_path(int k) const {
  if (k < 0 || k >= num_classes()) throw Error("tree '" + name_ + "': no class index " + std::to_string(k));
  const int L = num_levels();
  return std::vector<int>(paths_.begin() + static_cast<size_t>(k) * L, paths_.begin() + static_cast<size_t>(k + 1) * L);
}

std::vector<int> ClassTree::class_code(int k) const {
  std::vector<int> code = class_path(k);
  for (int& n : code) n = node(n).index;
  return code;
}

std::vector<float> ClassTree::encode(int class_id) const {
  const int k = class_index(class_id);
  if (k < 0) throw Error("tree '" + name_ + "': class id " + std::to_string(class_id) + " is not in the tree");
  std::vector<float> h(dims(), 0.0f);
  const std::vector<int> code = class_code(k);
  for (int l = 0; l < num_levels(); ++l) h[level_offset(l) + code[l]] = 1.0f;
  return h;
}

TreeDecoder tree_decoder(const std::string& name) {
  if (name == "path") return TreeDecoder::Path;
  if (name == "path_head") return TreeDecoder::PathWithHead;
  if (name == "greedy") return TreeDecoder::Greedy;
  throw Error("tree decoder '" + name + "' (choose path, path_head or greedy)");
}

const char* tree_decoder_name(TreeDecoder decoder) {
  switch (decoder) {
    case TreeDecoder::Path: return "path";
    case TreeDecoder::PathWithHead: return "path_head";
    case TreeDecoder::Greedy: return "greedy";
  }
  return "path";
}

void ClassTree::decode(const float* h, int* nodes_out, TreeDecoder decoder) const {
  if (decoder == TreeDecoder::PathWithHead)
    throw Error("tree '" + name_ + "': the path_head decoder needs F's logits (decode_path, or predict_levels with the head)");
  if (decoder == TreeDecoder::Path) decode_path(h, nullptr, nodes_out);
  else decode_greedy(h, nodes_out);
}

void ClassTree::decode_greedy(const float* h, int* nodes_out) const {
  int parent = num_nodes();  // the CSR entry of the top nodes
  for (int l = 0; l < num_levels(); ++l) {
    const float* block = h + offsets_[l];
    // Only the children of the node chosen at level l-1 compete; child i sits at slot i.
    double unused;
    const int best = best_child_of(first_child_, child_list_, parent,
                                   [&](int pos) { return double(block[nodes_[pos].index]); }, &unused);
    nodes_out[l] = nodes_[best].id;
    parent = best;
  }
}

// The best path by dynamic programming, deepest level first: score(n) = h at n's slot + the
// best score among n's children (for a leaf: its class's score, 0 without); then down from the
// best top node through each node's best child. The scratch is per thread: decode runs once
// per pixel.
void ClassTree::decode_path(const float* h, const float* class_scores, int* nodes_out) const {
  thread_local std::vector<double> score;
  thread_local std::vector<int> best_child;
  const int N = num_nodes();
  score.resize(size_t(N));
  best_child.resize(size_t(N));
  const auto score_of = [&](int pos) { return score[size_t(pos)]; };
  const auto best_of = [&](int parent, double* value) {
    return best_child_of(first_child_, child_list_, parent, score_of, value);
  };
  for (int pos : bottom_up_) {
    const TreeNode& n = nodes_[pos];
    double below = 0;
    if (first_child_[pos] < first_child_[pos + 1]) best_child[pos] = best_of(pos, &below);
    else if (class_scores) below = double(class_scores[leaf_class_index_[pos]]);
    score[pos] = double(h[offsets_[n.level] + n.index]) + below;
  }
  double unused;
  int pos = best_of(N, &unused);
  for (int l = 0; l < num_levels(); ++l, pos = best_child[pos]) nodes_out[l] = nodes_[pos].id;
}

ImageI32 ClassTree::level_labels(const ImageI32& labels, int level) const {
  if (level < 0 || level >= num_levels())
    throw Error("level_labels: level " + std::to_string(level) + " out of range (tree '" + name_ + "' has " +
                std::to_string(num_levels()) + ")");
  if (labels.channels != 1) throw Error("level_labels: the label image must have 1 channel");
  ImageI32 out(labels.width, labels.height, 1);
  const int L = num_levels();
  const long long n = static_cast<long long>(labels.data.size());
#pragma omp parallel for schedule(static)
  for (long long i = 0; i < n; ++i) {
    const int k = class_index(labels.data[i]);
    out.data[i] = k < 0 ? -1 : paths_[static_cast<size_t>(k) * L + level];
  }
  return out;
}

}  // namespace hierslam
