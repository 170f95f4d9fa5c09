// The tree-file loader rejects each malformed tree with a message naming the file and the
// node or class at fault.
#include <gtest/gtest.h>
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <fstream>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "test_support.h"

using namespace hierslam;
using nlohmann::json;

namespace {

// The small tree of small_trees.h as a file.
json base_tree() {
  return json::parse(R"({"format": "hierslam-tree", "version": 1, "name": "small",
    "source": {"tool": "test"},
    "levels": [2, 2],
    "nodes": [{"id": 0, "name": "a", "level": 0, "parent": null, "index": 0},
              {"id": 1, "name": "b", "level": 0, "parent": null, "index": 1},
              {"id": 2, "name": "a1", "level": 1, "parent": 0, "index": 0},
              {"id": 3, "name": "a2", "level": 1, "parent": 0, "index": 1},
              {"id": 4, "name": "b1", "level": 1, "parent": 1, "index": 0}],
    "classes": [{"id": 0, "name": "void", "leaf": 4}, {"id": 1, "name": "x", "leaf": 2},
                {"id": 5, "name": "y", "leaf": 3}]})");
}

class TreeFile : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = hierslam::testing::scratch_dir("tree-file"); }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Loads the base tree changed by `edit`; expects an Error whose message holds the file name
  // and every one of `words`.
  void expect_rejected(const std::string& name, const std::function<void(json&)>& edit,
                       const std::vector<std::string>& words) {
    json j = base_tree();
    edit(j);
    expect_rejected_text(name, j.dump(1), words);
  }
  void expect_rejected_text(const std::string& name, const std::string& text,
                            const std::vector<std::string>& words) {
    const std::string path = write(name + ".json", text);
    try {
      ClassTree::load(path);
      ADD_FAILURE() << name << ": accepted";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << name << ": " << msg;
      for (const std::string& w : words) EXPECT_NE(msg.find(w), std::string::npos) << name << ": " << msg;
    }
  }

  std::filesystem::path dir_;
};

}  // namespace

TEST_F(TreeFile, AcceptsTheBaseTree) {
  const ClassTree t = ClassTree::load(write("ok.json", base_tree().dump()));
  EXPECT_EQ(t.dims(), 4);
  EXPECT_EQ(t.name(), "small");
  EXPECT_EQ(t.class_path(2), (std::vector<int>{0, 3}));
}

TEST_F(TreeFile, RejectsUnreadableInput) {
  EXPECT_THROW(ClassTree::load((dir_ / "missing.json").string()), Error);
  expect_rejected_text("badjson", "{\"format\": \"hierslam-tree\", ", {"not valid JSON"});
  expect_rejected("format", [](json& j) { j["format"] = "other"; }, {"format"});
  expect_rejected("version", [](json& j) { j["version"] = 2; }, {"version 2"});
  expect_rejected("nolevels", [](json& j) { j.erase("levels"); }, {"`levels`"});
  expect_rejected("noindex", [](json& j) { j["nodes"][3].erase("index"); }, {"node 3", "`index`"});
  expect_rejected("leafstring", [](json& j) { j["classes"][1]["leaf"] = "2"; }, {"class 1", "`leaf`"});
}

// Levels next to INT_MAX overflowed `level + 1` (signed overflow, undefined behaviour that
// UBSan reports) when a node was checked against a parent not yet checked itself. Inputs made
// by hand after reading the code; fuzz_class_tree reports the overflow on both. Built in code:
// a file lists parents first, so it cannot hold them.
static void expect_build_rejects(std::vector<TreeNode> nodes, const std::vector<std::string>& words,
                                 std::vector<int> levels = {1, 1}) {
  try {
    ClassTree::build(std::move(nodes), {{0, "v", 1}}, std::move(levels), "t", "limit");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    for (const std::string& w : words) EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what();
  }
}

TEST(ClassTreeBuild, RejectsLevelsNearTheIntegerLimit) {
  // b's parent a claims level 2147483647: the level b must have is one more.
  expect_build_rejects({{1, "b", 1, 2, 0}, {2, "a", 2147483647, 0, 0}, {0, "r", 0, -1, 0}},
                       {"node 1 'b'", "is at level 2147483647 (expected 2147483648)"});
  // b at 2147483647 below a at 2147483646 passes its own check; a, below the top node, fails.
  expect_build_rejects({{1, "b", 2147483647, 2, 0}, {2, "a", 2147483646, 0, 0}, {0, "r", 0, -1, 0}},
                       {"node 2 'a'", "level 2147483646", "(expected 1)"});
}

TEST(ClassTreeBuild, RejectsParentCycles) {
  // In code, ids are free and parents may come later, so build() walks the parent chains.
  expect_build_rejects({{0, "r", 0, -1, 0}, {1, "b", 1, 2, 0}, {2, "a", 1, 1, 0}}, {"cycle", "node 1 'b'"});
  expect_build_rejects({{0, "r", 0, -1, 0}, {1, "b", 1, 1, 0}}, {"cycle", "node 1 'b'"});
}

// The shared table of tree rules (tests/semantics/tree_rules.json), which Python's check_tree
// is tested on too: each case's patched tree is accepted or refused with all of its words.
TEST(TreeRules, SharedTable) {
  const std::string path = std::string(HIERSLAM_SOURCE_DIR) + "/tests/semantics/tree_rules.json";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  const json table = json::parse(in);
  ASSERT_GE(table["cases"].size(), 20u);
  for (const json& c : table["cases"]) {
    const std::string name = c["name"];
    const std::string text = table["base"].patch(c["patch"]).dump();
    if (c.value("accepted", false)) {
      EXPECT_NO_THROW(ClassTree::parse(text, "case " + name)) << name;
      continue;
    }
    try {
      ClassTree::parse(text, "case " + name);
      ADD_FAILURE() << name << ": accepted";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind("case " + name + ": ", 0), 0u) << msg;
      for (const json& w : c["words"])
        EXPECT_NE(msg.find(w.get<std::string>()), std::string::npos) << name << ": " << msg;
    }
  }
}

TEST(ClassTreeBuild, RejectsInCode) {
  // The same checks apply to trees built in code; the source names them.
  try {
    ClassTree::build({{0, "a", 0, -1, 0}, {1, "b", 0, -1, 0}}, {{0, "void", 0}, {1, "x", 1}}, {}, "t", "my tree");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("my tree: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("both have index 0"), std::string::npos) << e.what();
  }
  // Empty levels are computed from the nodes.
  const ClassTree t = ClassTree::build({{0, "a", 0, -1, 0}, {1, "b", 0, -1, 1}, {2, "c", 0, -1, 2}},
                                       {{0, "void", 0}, {1, "x", 1}, {2, "y", 2}});
  EXPECT_EQ(t.levels(), (std::vector<int>{3}));
}
