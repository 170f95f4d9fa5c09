// The shipped trees, the coding (encode/decode round trip on every class), flat trees and the
// per-level ground truth.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <numeric>

#include "semantics/small_trees.h"

using namespace hierslam;
using hierslam::testing::small_tree;
using hierslam::testing::tree_path;

namespace {

// Every class: encode, decode, and compare with its path; the code is the nodes' indices.
void expect_round_trip(const ClassTree& tree) {
  std::vector<int> nodes(tree.num_levels());
  for (int k = 0; k < tree.num_classes(); ++k) {
    const int id = tree.classes()[k].id;
    ASSERT_EQ(tree.class_index(id), k);
    const std::vector<float> h = tree.encode(id);
    ASSERT_EQ(static_cast<int>(h.size()), tree.dims());
    EXPECT_EQ(std::accumulate(h.begin(), h.end(), 0.0f), float(tree.num_levels())) << "one 1 per level";
    tree.decode(h.data(), nodes.data());
    const std::vector<int> path = tree.class_path(k), code = tree.class_code(k);
    EXPECT_EQ(nodes, path) << "class " << id;
    EXPECT_EQ(tree.leaf_class(nodes.back()), id);
    for (int l = 0; l < tree.num_levels(); ++l) {
      EXPECT_EQ(tree.node(path[l]).level, l);
      EXPECT_EQ(tree.node(path[l]).index, code[l]);
      EXPECT_LT(code[l], tree.level_size(l));
      EXPECT_EQ(h[tree.level_offset(l) + code[l]], 1.0f);
      if (l > 0) EXPECT_EQ(tree.node(path[l]).parent, path[l - 1]);
    }
  }
}

}  // namespace

TEST(ClassTree, ReplicaTree) {
  const ClassTree tree = ClassTree::load(tree_path("replica"));
  EXPECT_EQ(tree.name(), "replica");
  EXPECT_EQ(tree.num_classes(), 102);
  EXPECT_EQ(tree.dims(), 27);
  EXPECT_EQ(tree.levels(), (std::vector<int>{3, 5, 7, 4, 4, 4}));
  EXPECT_EQ(tree.level_offset(0), 0);
  EXPECT_EQ(tree.level_offset(1), 3);
  EXPECT_EQ(tree.level_offset(6), 27);
  EXPECT_EQ(tree.children(-1).size(), 3u);
  expect_round_trip(tree);
}

TEST(ClassTree, ScanNetTrees) {
  const ClassTree raw = ClassTree::load(tree_path("scannet"));
  EXPECT_EQ(raw.num_classes(), 550);
  EXPECT_EQ(raw.dims(), 57);
  EXPECT_EQ(raw.classes().back().id, 1357);  // sparse raw ids
  EXPECT_EQ(raw.class_index(12), -1);   // a gap in them
  EXPECT_EQ(raw.class_index(1358), -1);
  expect_round_trip(raw);
  const ClassTree nyu = ClassTree::load(tree_path("scannet_nyu40"));
  EXPECT_EQ(nyu.num_classes(), 41);
  EXPECT_EQ(nyu.dims(), 21);
  expect_round_trip(nyu);
}

TEST(ClassTree, SmallTreeLookups) {
  const ClassTree t = small_tree();
  EXPECT_EQ(t.dims(), 4);
  EXPECT_EQ(t.num_nodes(), 5);
  EXPECT_EQ(t.children(-1), (std::vector<int>{0, 1}));
  EXPECT_EQ(t.children(0), (std::vector<int>{2, 3}));
  EXPECT_TRUE(t.children(2).empty());
  EXPECT_EQ(t.class_index(5), 2);
  EXPECT_EQ(t.class_index(2), -1);
  EXPECT_EQ(t.class_index(-3), -1);
  EXPECT_EQ(t.class_index(100000), -1);
  EXPECT_EQ(t.encode(5), (std::vector<float>{1, 0, 0, 1}));
  EXPECT_EQ(t.encode(0), (std::vector<float>{0, 1, 1, 0}));
  EXPECT_THROW(t.encode(3), Error);
  EXPECT_THROW(t.node(9), Error);
  EXPECT_EQ(t.leaf_class(0), -1);  // not a leaf
  expect_round_trip(t);
}

TEST(ClassTree, FlatTree) {
  const std::vector<ClassInfo> list = {{3, "c"}, {0, "void"}, {7, "g"}};
  const ClassTree flat = ClassTree::flat(list);
  EXPECT_EQ(flat.num_levels(), 1);
  EXPECT_EQ(flat.dims(), 3);
  EXPECT_EQ(flat.classes()[1].id, 3);  // sorted by id
  EXPECT_EQ(flat.encode(7), (std::vector<float>{0, 0, 1}));
  expect_round_trip(flat);
  // The flat tree of a hierarchical tree's classes (the `flat` mode): D = K.
  const ClassTree replica_flat = ClassTree::flat(ClassTree::load(tree_path("replica")).class_list());
  EXPECT_EQ(replica_flat.dims(), 102);
  expect_round_trip(replica_flat);
  EXPECT_THROW(ClassTree::flat({}), Error);
  EXPECT_THROW(ClassTree::flat({{1, "a"}, {1, "b"}}), Error);
}

TEST(ClassTree, EmptyTreeIsNone) {
  const ClassTree none;
  EXPECT_EQ(none.dims(), 0);
  EXPECT_EQ(none.num_levels(), 0);
  EXPECT_EQ(none.num_classes(), 0);
  EXPECT_EQ(none.class_index(0), -1);
}

TEST(ClassTree, LevelLabelsFromLeafLabels) {
  const ClassTree t = small_tree();
  ImageI32 labels(3, 2, 1);
  labels.data = {0, 1, 5, 2, -1, 5};  // 2 and -1 are unknown
  EXPECT_EQ(t.level_labels(labels, 0).data, (std::vector<int>{1, 0, 0, -1, -1, 0}));
  EXPECT_EQ(t.level_labels(labels, 1).data, (std::vector<int>{4, 2, 3, -1, -1, 3}));
  EXPECT_THROW(t.level_labels(labels, 2), Error);
}
