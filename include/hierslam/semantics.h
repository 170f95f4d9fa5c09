#pragma once
// Hierarchical semantics (Hier-SLAM, docs/method.md): the class tree and its coding,
// the inter- and cross-level losses with hand-written gradients, the linear head F and its
// Adam, top-down decoding, per-level ground truth and a colour palette.
//
// Coding. Each dataset class is a leaf of a tree whose leaves all sit at the last level L-1.
// A node is coded by its index among its siblings; level l has n_l slots (levels[l]), and a
// Gaussian's embedding h (D = sum_l n_l floats) is the concatenation of the per-level blocks:
// block l is h[level_offset(l) .. level_offset(l) + n_l). The flat encoding is the one-level
// tree (D = K, the number of classes); the `none` mode is the empty tree (D = 0).
//
// Ids. Three kinds of integer appear here:
//  - class ids: the dataset's own (0 = void; sparse, e.g. ScanNet's raw ids up to ~1400);
//  - class indices k = 0 .. K-1: the classes sorted by id; row k of F is class k;
//  - node ids: those of the tree file (docs/formats.md, "Class-tree file"); in images, -1 = no node.
// A label-image id that the tree does not list (or a negative one) is *unknown*: it is
// ignored by the losses (not taken as void: an unlisted object is not void) and maps to -1 in
// the per-level ground-truth images. Void (id 0) is a class like the others when the tree
// maps it (all shipped trees do), so it is trained and evaluated (as the papers' mIoU does,
// docs/method.md "Evaluation");
// SemanticLossOptions::ignore_void leaves it out of the losses instead.
//
// Images are hierslam::ImageF / ImageI32, W x H x C interleaved; rendered semantics are
// W x H x D. Sums are taken in double in a fixed order (fixed pixel chunks), so results do not
// depend on the number of OpenMP threads. Every error throws hierslam::Error naming the file,
// node, class or argument at fault.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <hierslam/class_list.h>
#include <hierslam/image.h>

namespace hierslam {

// ---------------------------------------------------------------------------------------------
// The tree

/// One node as in the tree file. parent = -1 for the top nodes (the file's null).
struct TreeNode {
  int id = 0;
  std::string name;
  int level = 0;
  int parent = -1;
  int index = 0;  ///< position among its siblings = its slot in its level's block
};

/// One dataset class and the leaf (node id) it maps to.
struct TreeClass {
  int id = 0;
  std::string name;
  int leaf = 0;
};

/// How an embedding h becomes one node per level.
enum class TreeDecoder {
  /// The most probable root-to-leaf path under the per-level softmaxes the inter-level loss
  /// trains: argmax over the tree's paths of prod_l softmax(h_l)[code_l]. Every level's
  /// normaliser is the same for all paths, so this is the path with the largest sum of its
  /// slots' values, sum_l h_l[code_l]: exact, in one pass up the tree (O(nodes) per pixel).
  /// Every level's label comes from that one path.
  Path,
  /// Top down: level 0 takes the argmax over the top nodes' slots, level l the argmax over the
  /// slots of the children of the node chosen at level l-1 only. A blend of two objects' codes
  /// can follow one at one level and the other at the next.
  Greedy,
  /// Path, with F's scores as a prior at the leaves: the path maximising sum_l h_l[code_l] +
  /// z_k, z = F(h)'s logits and k the path's class (the most probable path under the per-level
  /// softmaxes and softmax(F(h)) together). Needs F: ClassTree::decode_path with the logits, or
  /// predict_levels with the head.
  PathWithHead,
};
/// The decoder named "path", "path_head" or "greedy"; throws hierslam::Error naming them
/// otherwise.
TreeDecoder tree_decoder(const std::string& name);
/// "path", "path_head" or "greedy".
const char* tree_decoder_name(TreeDecoder decoder);

class ClassTree {
 public:
  /// The empty tree: no levels, no classes, D = 0 (the `none` mode).
  ClassTree() = default;

  /// Reads and validates a tree file (docs/formats.md, "Class-tree file", lists the rules).
  /// Throws hierslam::Error naming the file and the node or class at fault: bad JSON, wrong
  /// `format`/`version`, a missing or mistyped field, a node id that is not its position, a
  /// parent listed after its child or missing, a name used twice, a level that is not the
  /// parent's + 1, sibling indices not exactly 0..k-1, a leaf above the last level, `levels`
  /// that do not match the largest children counts (levels[0] = number of top nodes), a class
  /// id listed twice, a leaf that is not a last-level node, a leaf mapped by two classes or by
  /// none, no void class (id 0).
  static ClassTree load(const std::string& path);
  /// The same from JSON text; `source` names it in the messages.
  static ClassTree parse(const std::string& json_text, const std::string& source = "tree");
  /// The checks of a tree built in code: those of a file except that ids may be any distinct
  /// numbers in any order (the parent chains are then checked for cycles), names may repeat
  /// and there need be no void class. Empty `levels`: computed from the nodes.
  static ClassTree build(std::vector<TreeNode> nodes, std::vector<TreeClass> classes,
                         std::vector<int> levels = {}, std::string name = "tree",
                         const std::string& source = "tree");
  /// The one-level tree of a class list (D = K): node i = class i of the list sorted by id,
  /// named as it. Throws on an empty list or a duplicate id.
  static ClassTree flat(const std::vector<ClassInfo>& classes, std::string name = "flat");

  const std::string& name() const { return name_; }
  int num_levels() const { return static_cast<int>(levels_.size()); }
  /// n_l for every level (root side first).
  const std::vector<int>& levels() const { return levels_; }
  int level_size(int level) const { return levels_.at(level); }
  /// Where level l's block starts in h; level_offset(num_levels()) = dims().
  int level_offset(int level) const { return offsets_.at(level); }
  /// D = sum of the level sizes.
  int dims() const { return offsets_.empty() ? 0 : offsets_.back(); }

  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  /// The nodes in file order.
  const std::vector<TreeNode>& nodes() const { return nodes_; }
  /// The node with this id; throws when there is none.
  const TreeNode& node(int node_id) const;
  /// The ids of a node's children (-1: the top nodes), in index order.
  std::vector<int> children(int node_id) const;

  /// K, the number of classes.
  int num_classes() const { return static_cast<int>(classes_.size()); }
  /// The classes sorted by id: classes()[k] is class index k.
  const std::vector<TreeClass>& classes() const { return classes_; }
  /// The classes as a class list (id, name), for ClassTree::flat of the same classes.
  std::vector<ClassInfo> class_list() const;
  /// The class index of a dataset class id, -1 when unknown (not listed, or negative).
  int class_index(int class_id) const {
    return class_id >= 0 && static_cast<size_t>(class_id) < id_to_index_.size()
               ? id_to_index_[class_id] : -1;
  }
  /// Root-to-leaf node ids of class index k, one per level.
  std::vector<int> class_path(int k) const;
  /// Root-to-leaf sibling indices (the code) of class index k, one per level.
  std::vector<int> class_code(int k) const;

  /// The target of a class id: D floats, per level 1 at the slot of its path's node, else 0.
  /// Throws on an unknown id.
  std::vector<float> encode(int class_id) const;
  /// Decodes one embedding h (D floats) to a root-to-leaf path, num_levels() node ids written
  /// to `nodes_out` (TreeDecoder: the best path, by default, or greedy top down). Ties go to
  /// the lower index; NaN never wins.
  /// TreeDecoder::PathWithHead needs F's logits: it throws here (use decode_path).
  void decode(const float* h, int* nodes_out, TreeDecoder decoder = TreeDecoder::Path) const;
  /// The best path (TreeDecoder::Path) when the leaf of each class index k also scores
  /// class_scores[k] (num_classes() values; null: none): TreeDecoder::PathWithHead with F's
  /// logits.
  void decode_path(const float* h, const float* class_scores, int* nodes_out) const;
  /// The class id of a leaf node id (-1 when it is not a mapped leaf).
  int leaf_class(int node_id) const;

  /// Per-level ground truth on the fly from a label image of class ids (W x H x 1): the node
  /// id at `level` of each pixel's class path, -1 for unknown ids.
  ImageI32 level_labels(const ImageI32& labels, int level) const;

 private:
  std::string name_;
  std::vector<int> levels_, offsets_;
  std::vector<TreeNode> nodes_;
  std::vector<TreeClass> classes_;
  std::vector<int> id_to_index_;     // class id -> class index, -1 = unknown
  std::vector<int> node_slot_;       // node id -> position in nodes_, -1 = none
  std::vector<int> paths_;           // K x L node ids
  std::vector<int> first_child_;     // per node position (+1 slot at the end for the roots):
  std::vector<int> child_list_;      //   children positions in index order (CSR)
  std::vector<int> leaf_class_;      // per node position: class id, -1
  std::vector<int> bottom_up_;       // node positions, deepest level first (the path decoder)

  std::vector<int> leaf_class_index_;  // per node position: class index, -1

  void decode_greedy(const float* h, int* nodes_out) const;
};

// ---------------------------------------------------------------------------------------------
// The linear head F: D -> K, logits = W h + b, trained with its own Adam.

/// The Adam state of a LinearHead, for checkpoints (moments over [W row-major, b]).
struct AdamState {
  std::vector<float> first_moment, second_moment;
  int steps = 0;
};

class LinearHead {
 public:
  /// Gradients of a loss wrt W (K x D, row-major) and b (K).
  struct Gradient {
    std::vector<float> weights, bias;
  };

  LinearHead() = default;
  /// F for D inputs and K classes, initialised as PyTorch's 1x1 conv (the reference's F):
  /// W and b uniform in [-1/sqrt(D), 1/sqrt(D)), from a fixed generator seeded with `seed`.
  /// Adam: lr 5e-4 (the reference's), betas 0.9 / 0.999, eps 1e-8 (torch's default).
  LinearHead(int dims, int classes, uint32_t seed = 0);

  int dims() const { return dims_; }
  int classes() const { return classes_; }
  /// W, K x D row-major (row k = class index k), then b: one buffer of K * D + K floats.
  const std::vector<float>& parameters() const { return params_; }
  std::vector<float>& parameters() { return params_; }
  const float* weights() const { return params_.data(); }
  const float* bias() const { return params_.data() + static_cast<size_t>(classes_) * dims_; }
  /// Bytes F holds: its parameters and Adam's two moments of them (the part of metrics.json's
  /// semantic_bytes that is not the map's embeddings).
  size_t state_bytes() const { return 3 * sizeof(float) * params_.size(); }

  /// logits[k] = sum_d W[k][d] h[d] + b[k] (fixed order), for one embedding.
  void apply(const float* h, float* logits) const;

  double learning_rate() const { return lr_; }
  void set_learning_rate(double lr) { lr_ = lr; }
  /// One Adam step with this gradient (sizes K * D and K; throws otherwise):
  ///   m = b1 m + (1 - b1) g, v = b2 v + (1 - b2) g^2,
  ///   p -= lr (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps).
  /// The state persists across mapping steps (F is one network for the whole run).
  void adam_step(const Gradient& gradient);
  /// Forgets the Adam moments and step count.
  void reset_optimizer();
  AdamState optimizer_state() const { return adam_; }
  /// Restores a state from optimizer_state(); throws when its sizes do not fit.
  void restore_optimizer_state(AdamState state);

 private:
  int dims_ = 0, classes_ = 0;
  std::vector<float> params_;
  AdamState adam_;
  double lr_ = 5e-4;
  double beta1_ = 0.9, beta2_ = 0.999, eps_ = 1e-8;
};

// ---------------------------------------------------------------------------------------------
// Losses

/// L_sem = inter * L_inter + cross * L_cross.
struct SemanticLossWeights {
  double inter = 1.0;
  double cross = 0.0;
};

/// The iteration (counted from 0 within each mapping step) from which L_cross is on:
/// round(14 / 60 * mapping_iterations), half up (60 -> 14 as the reference, 30 -> 7, 10 -> 2,
/// 1 or 2 -> 0 so that F trains even then). mapping_iterations < 1 throws.
int semantic_switch_iteration(int mapping_iterations);
/// The reference schedule: {1, 0} before the switch iteration, {1, 5} from it on.
SemanticLossWeights semantic_loss_weights(int iteration, int mapping_iterations);

struct SemanticLossOptions {
  /// Leave void (class id 0) pixels out of both losses, as unknown ids are.
  bool ignore_void = false;
};

struct SemanticLossValue {
  double total = 0;   ///< inter * L_inter + cross * L_cross
  double inter = 0;   ///< L_inter
  double cross = 0;   ///< L_cross; 0 (not evaluated) when weights.cross == 0
  size_t pixels = 0;  ///< labelled pixels counted (N)
};

/// The semantic losses of a rendered semantic image `semantics` (W x H x D) against a label
/// image of class ids (W x H x 1). Over the N labelled pixels p (known class, mask != 0 where
/// a mask is given, not void with ignore_void), with z_p,l block l of h_p and t_p,l the code
/// of p's class at level l:
///   L_inter = sum_l (1/N) sum_p CE(softmax(z_p,l), t_p,l)     (softmax over all n_l slots)
///   L_cross = (1/N) sum_p CE(softmax(W h_p + b), k_p)
/// N = 0 gives 0 and zero gradients. `head` is used only when weights.cross != 0 and then
/// must be D -> K of this tree.
/// grad_semantics: dL_sem/dH (W x H x D, overwritten; 0 at unlabelled pixels), the image to
/// pass as RenderGradInput::semantics (times the caller's loss weight). grad_head: dL_sem/dW
/// and dL_sem/db (zero when weights.cross == 0).
SemanticLossValue semantic_loss(const ClassTree& tree, const LinearHead& head,
                                const ImageF& semantics, const ImageI32& labels,
                                SemanticLossWeights weights, const SemanticLossOptions& options = {},
                                const ImageU8* mask = nullptr, ImageF* grad_semantics = nullptr,
                                LinearHead::Gradient* grad_head = nullptr);

/// The class index (0..K-1) of each pixel of a label image (W x H x 1 class ids) as
/// semantic_loss counts it, -1 for the pixels it leaves out (unknown ids, void with
/// ignore_void, mask == 0); `counted` (may be null) receives N, the pixels >= 0. What an
/// optimizer that computes the loss itself (MapOptimizer::set_view_targets) is given.
ImageI32 semantic_targets(const ClassTree& tree, const ImageI32& labels,
                          const SemanticLossOptions& options = {}, const ImageU8* mask = nullptr,
                          size_t* counted = nullptr);

/// What mapping calls once per mapping iteration: the tree, F with its Adam, the schedule.
class SemanticTrainer {
 public:
  struct Settings {
    int mapping_iterations = 60;   ///< per mapping step, for the schedule's switch
    double head_learning_rate = 5e-4;
    uint32_t seed = 0;             ///< F's initialisation
    /// > 0: F starts as the decoder of the tree's codes instead, W row k = this x class k's
    /// code (ClassTree::encode), b = 0: on a code h, class k's logit is this x the levels where
    /// k's code agrees with h, largest at h's own class (mapping.semantic_init "labels").
    double head_from_codes = 0;
    SemanticLossOptions loss;
  };

  SemanticTrainer() = default;
  SemanticTrainer(ClassTree tree, const Settings& settings);

  /// One mapping iteration (`iteration` counted from 0 within the mapping step): the loss
  /// scale * L_sem with the scheduled weights, its gradient wrt the render into
  /// `grad_semantics` (for RenderGradInput::semantics), and one Adam step of F on
  /// scale * dL_sem/dF when the cross weight is on (no step before the switch, where that
  /// gradient is zero). `scale` is the mapping's semantic weight (0.2 Replica, 0.1 ScanNet).
  /// In the result, total = scale * L_sem (what to add to the mapping loss); inter and cross
  /// are the unweighted L_inter and L_cross.
  SemanticLossValue mapping_iteration(int iteration, const ImageF& semantics,
                                      const ImageI32& labels, double scale,
                                      ImageF* grad_semantics, const ImageU8* mask = nullptr);
  /// The two halves of mapping_iteration for a loss computed elsewhere (a device map
  /// optimizer): the scheduled weights of `iteration` times `scale`, and, after the loss, F's
  /// Adam step on its gradient `grad_head` (taken with those weights), made only when the
  /// cross weight is on and pixels were counted, as mapping_iteration does.
  SemanticLossWeights iteration_weights(int iteration, double scale) const;
  void step_head(const SemanticLossWeights& weights, size_t pixels, const LinearHead::Gradient& grad_head);

  const ClassTree& tree() const { return tree_; }
  const LinearHead& head() const { return head_; }
  LinearHead& head() { return head_; }
  const Settings& settings() const { return settings_; }

 private:
  ClassTree tree_;
  LinearHead head_;
  Settings settings_;
};

// ---------------------------------------------------------------------------------------------
// Prediction and renders

/// Per level, the node id decoded (ClassTree::decode with `decoder`) at each pixel of a rendered
/// semantic image (W x H x D): num_levels() images W x H x 1. For evaluation compare them
/// with tree.level_labels(gt, l) using eval's frame_miou / mean_iou (per-level mIoU,
/// docs/method.md "Evaluation"); this layer does not depend on eval.
/// TreeDecoder::PathWithHead needs `head` (F of the same tree).
std::vector<ImageI32> predict_levels(const ClassTree& tree, const ImageF& semantics,
                                     TreeDecoder decoder = TreeDecoder::Path, const LinearHead* head = nullptr);
/// The final labels: the class id of argmax_k softmax(F(h)) per pixel (ties: lower index).
ImageI32 predict_classes(const ClassTree& tree, const LinearHead& head, const ImageF& semantics);
/// The class id of the decoded leaf per pixel (the flat mode's prediction: its argmax).
ImageI32 predict_leaf_classes(const ClassTree& tree, const ImageF& semantics);

/// A fixed colour in (0, 1] per id >= 0 (golden-ratio hues, varied saturation and value):
/// the same id gives the same colour everywhere; neighbouring ids differ clearly.
void palette_color(int id, float rgb[3]);
/// An RGB image (W x H x 3, [0, 1]) of an id image: palette_color per pixel, black for ids
/// < 0 and, with void_black, for id 0 (for class images, as Semantic-NeRF draws void).
ImageF colorize(const ImageI32& ids, bool void_black = false);

}  // namespace hierslam
