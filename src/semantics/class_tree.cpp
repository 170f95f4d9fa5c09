// ClassTree: validation of a tree (from a file or built in code) and its lookup tables.
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

namespace hierslam {

namespace {

// Ids index dense lookup tables; this bounds their size (ScanNet's raw ids stay below 1400).
constexpr int kMaxId = 10'000'000;

std::string describe(const TreeNode& n) { return "node " + std::to_string(n.id) + " '" + n.name + "'"; }
std::string describe(const TreeClass& c) { return "class " + std::to_string(c.id) + " '" + c.name + "'"; }

// Failures name the source (the file, or what built the tree).
struct Fail {
  const std::string& source;
  [[noreturn]] void operator()(const std::string& what) const { throw Error(source + ": " + what); }
};

// Node ids unique and in range: the position in `nodes` of each id (-1: no such node).
std::vector<int> node_slots(const std::vector<TreeNode>& nodes, const Fail& fail) {
  int max_id = 0;
  for (const TreeNode& n : nodes) {
    if (n.id < 0 || n.id > kMaxId)
      fail(describe(n) + ": id out of range (0.." + std::to_string(kMaxId) + ")");
    max_id = std::max(max_id, n.id);
  }
  std::vector<int> slots(static_cast<size_t>(max_id) + 1, -1);
  for (int i = 0; i < static_cast<int>(nodes.size()); ++i) {
    int& slot = slots[nodes[i].id];
    if (slot >= 0) fail(describe(nodes[i]) + ": node id listed twice (also " + describe(nodes[slot]) + ")");
    slot = i;
  }
  return slots;
}

// Each node's parent as a position (-1: a top node); every parent exists.
std::vector<int> parent_positions(const std::vector<TreeNode>& nodes, const std::vector<int>& slots,
                                  const Fail& fail) {
  const auto position = [&](int id) { return id >= 0 && static_cast<size_t>(id) < slots.size() ? slots[id] : -1; };
  std::vector<int> parent_pos(nodes.size(), -1);
  for (size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].parent == -1) continue;
    parent_pos[i] = position(nodes[i].parent);
    if (parent_pos[i] < 0)
      fail(describe(nodes[i]) + ": parent " + std::to_string(nodes[i].parent) + " does not exist");
  }
  return parent_pos;
}

// No cycles (checked before the levels, which a cycle would otherwise fail first): walk each
// parent chain, 1 = on the current walk, 2 = known to reach a top node.
void check_no_cycles(const std::vector<TreeNode>& nodes, const std::vector<int>& parent_pos, const Fail& fail) {
  const int N = static_cast<int>(nodes.size());
  std::vector<char> state(N, 0);
  std::vector<int> walk;
  for (int i = 0; i < N; ++i) {
    walk.clear();
    int j = i;
    while (j >= 0 && state[j] == 0) {
      state[j] = 1;
      walk.push_back(j);
      j = parent_pos[j];
    }
    if (j >= 0 && state[j] == 1) {
      std::string chain = describe(nodes[j]);
      for (int k = parent_pos[j]; ; k = parent_pos[k]) {
        chain += " -> " + std::to_string(nodes[k].id);
        if (k == j) break;
      }
      fail(describe(nodes[j]) + ": its parents form a cycle (" + chain + ")");
    }
    for (int k : walk) state[k] = 2;
  }
}

// Levels: top nodes at 0, every other node one below its parent; returns the number of levels.
// A parent's level is not checked yet when its child is, so it may be anything (INT_MAX:
// hence the long long).
int checked_level_count(const std::vector<TreeNode>& nodes, const std::vector<int>& parent_pos, const Fail& fail) {
  for (size_t i = 0; i < nodes.size(); ++i) {
    const TreeNode& n = nodes[i];
    if (parent_pos[i] < 0 && n.level != 0)
      fail(describe(n) + ": a top node (parent null) must be at level 0, not " + std::to_string(n.level));
    if (parent_pos[i] < 0) continue;
    const long long expected = static_cast<long long>(nodes[parent_pos[i]].level) + 1;
    if (n.level != expected)
      fail(describe(n) + ": level " + std::to_string(n.level) + " but its parent " +
           describe(nodes[parent_pos[i]]) + " is at level " + std::to_string(nodes[parent_pos[i]].level) +
           " (expected " + std::to_string(expected) + ")");
  }
  // Every level is now a depth below a top node, so smaller than N.
  int num_levels = 0;
  for (const TreeNode& n : nodes) num_levels = std::max(num_levels, n.level + 1);
  return num_levels;
}

// Children of each position in index order (entry N holds the top nodes), their indices
// 0..k-1; every leaf at the last level.
std::vector<std::vector<int>> children_in_index_order(const std::vector<TreeNode>& nodes,
                                                      const std::vector<int>& parent_pos, int num_levels,
                                                      const Fail& fail) {
  const int N = static_cast<int>(nodes.size());
  std::vector<std::vector<int>> kids(N + 1);
  for (int i = 0; i < N; ++i) kids[parent_pos[i] < 0 ? N : parent_pos[i]].push_back(i);
  for (int p = 0; p <= N; ++p) {
    auto& c = kids[p];
    const std::string owner = p == N ? std::string("the top nodes") : "the children of " + describe(nodes[p]);
    std::sort(c.begin(), c.end(), [&](int a, int b) {
      return nodes[a].index != nodes[b].index ? nodes[a].index < nodes[b].index : a < b;
    });
    for (size_t k = 0; k < c.size(); ++k) {
      const TreeNode& n = nodes[c[k]];
      if (k > 0 && nodes[c[k - 1]].index == n.index)
        fail(describe(nodes[c[k - 1]]) + " and " + describe(n) + " both have index " +
             std::to_string(n.index) + " among " + owner);
      if (n.index != static_cast<int>(k))
        fail(describe(n) + ": index " + std::to_string(n.index) + " among " + owner + " (" +
             std::to_string(c.size()) + " nodes: the indices must be 0.." + std::to_string(c.size() - 1) + ")");
    }
  }
  for (int i = 0; i < N; ++i)
    if (kids[i].empty() && nodes[i].level != num_levels - 1)
      fail(describe(nodes[i]) + " is a leaf at level " + std::to_string(nodes[i].level) +
           ", above the last level " + std::to_string(num_levels - 1));
  return kids;
}

// levels[l] = the largest number of children of a level l-1 node (levels[0] = top nodes): the
// given `levels` checked against it, or it when none are given.
std::vector<int> checked_level_sizes(const std::vector<TreeNode>& nodes, const std::vector<std::vector<int>>& kids,
                                     int num_levels, std::vector<int> levels, const Fail& fail) {
  const int N = static_cast<int>(nodes.size());
  std::vector<int> sizes(num_levels, 0), widest(num_levels, -1);
  sizes[0] = static_cast<int>(kids[N].size());
  for (int i = 0; i < N; ++i) {
    const int l = nodes[i].level + 1;
    if (l < num_levels && static_cast<int>(kids[i].size()) > sizes[l]) {
      sizes[l] = static_cast<int>(kids[i].size());
      widest[l] = i;
    }
  }
  if (levels.empty()) return sizes;
  if (static_cast<int>(levels.size()) != num_levels)
    fail("`levels` has " + std::to_string(levels.size()) + " entries but the nodes span " +
         std::to_string(num_levels) + " levels");
  for (int l = 0; l < num_levels; ++l)
    if (levels[l] != sizes[l])
      fail("levels[" + std::to_string(l) + "] = " + std::to_string(levels[l]) + " but " +
           (l == 0 ? "there are " + std::to_string(sizes[0]) + " top nodes"
                   : "the most children of a level-" + std::to_string(l - 1) + " node is " +
                         std::to_string(sizes[l]) + " (" + describe(nodes[widest[l]]) + ")"));
  return levels;
}

// Classes (sorted here by id): unique ids >= 0, each mapped to its own last-level leaf, every
// leaf mapped.
void check_classes(std::vector<TreeClass>& classes, const std::vector<TreeNode>& nodes, const std::vector<int>& slots,
                   const std::vector<std::vector<int>>& kids, const Fail& fail) {
  const int N = static_cast<int>(nodes.size());
  std::sort(classes.begin(), classes.end(), [](const TreeClass& a, const TreeClass& b) { return a.id < b.id; });
  std::vector<int> mapped_by(N, -1);
  for (size_t k = 0; k < classes.size(); ++k) {
    const TreeClass& c = classes[k];
    if (c.id < 0 || c.id > kMaxId) fail(describe(c) + ": id out of range (0.." + std::to_string(kMaxId) + ")");
    if (k > 0 && classes[k - 1].id == c.id)
      fail(describe(c) + ": class id listed twice (also '" + classes[k - 1].name + "')");
    const int leaf = c.leaf >= 0 && static_cast<size_t>(c.leaf) < slots.size() ? slots[c.leaf] : -1;
    if (leaf < 0) fail(describe(c) + ": leaf " + std::to_string(c.leaf) + " is not a node");
    if (!kids[leaf].empty())
      fail(describe(c) + ": leaf " + describe(nodes[leaf]) + " is not a leaf (it has children)");
    if (mapped_by[leaf] >= 0)
      fail(describe(c) + ": " + describe(nodes[leaf]) + " is already the leaf of " +
           describe(classes[mapped_by[leaf]]) + " (a class mapped twice)");
    mapped_by[leaf] = static_cast<int>(k);
  }
  for (int i = 0; i < N; ++i)
    if (kids[i].empty() && mapped_by[i] < 0) fail(describe(nodes[i]) + " is a leaf that no class maps to");
}

}  // namespace

// The checks run in this order, each assuming the ones before passed (a message names the
// first rule broken).
ClassTree ClassTree::build(std::vector<TreeNode> nodes, std::vector<TreeClass> classes,
                           std::vector<int> levels, std::string name, const std::string& source) {
  const Fail fail{source};
  if (nodes.empty()) fail("the tree has no nodes");
  if (classes.empty()) fail("the tree has no classes");
  ClassTree t;
  t.name_ = std::move(name);
  const int N = static_cast<int>(nodes.size());
  t.node_slot_ = node_slots(nodes, fail);
  const std::vector<int> parent_pos = parent_positions(nodes, t.node_slot_, fail);
  check_no_cycles(nodes, parent_pos, fail);
  const int num_levels = checked_level_count(nodes, parent_pos, fail);
  const std::vector<std::vector<int>> kids = children_in_index_order(nodes, parent_pos, num_levels, fail);
  levels = checked_level_sizes(nodes, kids, num_levels, std::move(levels), fail);
  check_classes(classes, nodes, t.node_slot_, kids, fail);

  // Lookup tables.
  t.levels_ = levels;
  t.offsets_.assign(num_levels + 1, 0);
  for (int l = 0; l < num_levels; ++l) t.offsets_[l + 1] = t.offsets_[l] + levels[l];
  t.first_child_.assign(N + 2, 0);
  for (int p = 0; p <= N; ++p) {
    t.first_child_[p + 1] = t.first_child_[p] + static_cast<int>(kids[p].size());
    t.child_list_.insert(t.child_list_.end(), kids[p].begin(), kids[p].end());
  }
  t.id_to_index_.assign(static_cast<size_t>(classes.back().id) + 1, -1);
  t.leaf_class_.assign(N, -1);
  t.leaf_class_index_.assign(N, -1);
  t.paths_.assign(classes.size() * num_levels, -1);
  for (size_t k = 0; k < classes.size(); ++k) {
    t.id_to_index_[classes[k].id] = static_cast<int>(k);
    int j = t.node_slot_[classes[k].leaf];
    t.leaf_class_[j] = classes[k].id;
    t.leaf_class_index_[j] = static_cast<int>(k);
    for (int l = num_levels - 1; l >= 0; --l, j = parent_pos[j]) t.paths_[k * num_levels + l] = nodes[j].id;
  }
  // Deepest level first, for the path decoder (encoding.cpp).
  t.bottom_up_.resize(size_t(N));
  for (int i = 0; i < N; ++i) t.bottom_up_[size_t(i)] = i;
  std::stable_sort(t.bottom_up_.begin(), t.bottom_up_.end(),
                   [&](int a, int b) { return nodes[a].level > nodes[b].level; });
  t.nodes_ = std::move(nodes);
  t.classes_ = std::move(classes);
  return t;
}

ClassTree ClassTree::flat(const std::vector<ClassInfo>& classes, std::string name) {
  std::vector<ClassInfo> sorted = classes;
  std::stable_sort(sorted.begin(), sorted.end(), [](const ClassInfo& a, const ClassInfo& b) { return a.id < b.id; });
  std::vector<TreeNode> nodes;
  std::vector<TreeClass> tree_classes;
  for (size_t i = 0; i < sorted.size(); ++i) {
    const int n = static_cast<int>(i);
    nodes.push_back({n, sorted[i].name, 0, -1, n});
    tree_classes.push_back({sorted[i].id, sorted[i].name, n});
  }
  return build(std::move(nodes), std::move(tree_classes), {}, name, "flat tree '" + name + "'");
}

const TreeNode& ClassTree::node(int node_id) const {
  const int p = node_id >= 0 && static_cast<size_t>(node_id) < node_slot_.size() ? node_slot_[node_id] : -1;
  if (p < 0) throw Error("tree '" + name_ + "': no node " + std::to_string(node_id));
  return nodes_[p];
}

std::vector<int> ClassTree::children(int node_id) const {
  if (nodes_.empty()) return {};
  const int p = node_id == -1 ? num_nodes() : node_slot_[node(node_id).id];
  std::vector<int> ids;
  for (int i = first_child_[p]; i < first_child_[p + 1]; ++i) ids.push_back(nodes_[child_list_[i]].id);
  return ids;
}

std::vector<ClassInfo> ClassTree::class_list() const {
  std::vector<ClassInfo> list;
  for (const TreeClass& c : classes_) list.push_back({c.id, c.name});
  return list;
}

int ClassTree::leaf_class(int node_id) const {
  const int p = node_id >= 0 && static_cast<size_t>(node_id) < node_slot_.size() ? node_slot_[node_id] : -1;
  return p < 0 ? -1 : leaf_class_[p];
}

}  // namespace hierslam
