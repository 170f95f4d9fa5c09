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
// by hand after reading the code; fuzz_class_tree reports the overflow on both.
TEST_F(TreeFile, RejectsLevelsNearTheIntegerLimit) {
  // b's parent a claims level 2147483647: the level b must have is one more.
  expect_rejected_text("level_max_parent",
                       R"({"format":"hierslam-tree","version":1,"levels":[1,1],"nodes":[)"
                       R"({"id":1,"name":"b","level":1,"parent":2,"index":0},)"
                       R"({"id":2,"name":"a","level":2147483647,"parent":0,"index":0},)"
                       R"({"id":0,"name":"r","level":0,"parent":null,"index":0}],)"
                       R"("classes":[{"id":0,"name":"v","leaf":1}]})",
                       {"node 1 'b'", "is at level 2147483647 (expected 2147483648)"});
  // b at 2147483647 below a at 2147483646 passes its own check; a, below the top node, fails.
  expect_rejected_text("level_max_child",
                       R"({"format":"hierslam-tree","version":1,"levels":[1,1],"nodes":[)"
                       R"({"id":1,"name":"b","level":2147483647,"parent":2,"index":0},)"
                       R"({"id":2,"name":"a","level":2147483646,"parent":0,"index":0},)"
                       R"({"id":0,"name":"r","level":0,"parent":null,"index":0}],)"
                       R"("classes":[{"id":0,"name":"v","leaf":1}]})",
                       {"node 2 'a'", "level 2147483646", "(expected 1)"});
}

TEST_F(TreeFile, RejectsBadNodes) {
  expect_rejected("dupnode", [](json& j) { j["nodes"][4]["id"] = 3; }, {"node 3", "listed twice"});
  expect_rejected("noparent", [](json& j) { j["nodes"][4]["parent"] = 9; },
                  {"node 4 'b1'", "parent 9 does not exist"});
  expect_rejected("cycle", [](json& j) { j["nodes"][0]["parent"] = 2; }, {"cycle", "node 0 'a'"});
  expect_rejected("selfparent", [](json& j) { j["nodes"][1]["parent"] = 1; }, {"cycle", "node 1 'b'"});
  expect_rejected("level", [](json& j) { j["nodes"][4]["level"] = 2; }, {"node 4 'b1'", "level 2", "node 1 'b'"});
  expect_rejected("rootlevel", [](json& j) { j["nodes"][1]["level"] = 1; }, {"node 1 'b'", "level 0"});
  expect_rejected("dupindex", [](json& j) { j["nodes"][3]["index"] = 0; },
                  {"node 2 'a1'", "node 3 'a2'", "both have index 0", "node 0 'a'"});
  expect_rejected("gapindex", [](json& j) { j["nodes"][3]["index"] = 2; }, {"node 3 'a2'", "index 2", "0..1"});
  expect_rejected("rootindex", [](json& j) { j["nodes"][1]["index"] = 5; }, {"node 1 'b'", "top nodes"});
  expect_rejected("highleaf", [](json& j) {
        j["nodes"].erase(4);
        j["classes"][0]["leaf"] = 1;
      }, {"node 1 'b'", "leaf at level 0", "above the last level 1"});
}

TEST_F(TreeFile, RejectsLevelSizes) {
  expect_rejected("levelsize", [](json& j) { j["levels"] = {2, 3}; }, {"levels[1] = 3", "node 0 'a'"});
  expect_rejected("rootsize", [](json& j) { j["levels"] = {3, 2}; }, {"levels[0] = 3", "2 top nodes"});
  expect_rejected("levelcount", [](json& j) { j["levels"] = {2, 2, 1}; }, {"3 entries", "2 levels"});
  expect_rejected("levelzero", [](json& j) { j["levels"] = {2, 0}; }, {"levels[1]"});
}

TEST_F(TreeFile, RejectsBadClasses) {
  expect_rejected("mappedtwice", [](json& j) { j["classes"][2]["leaf"] = 2; },
                  {"class 5 'y'", "node 2 'a1'", "class 1 'x'", "mapped twice"});
  expect_rejected("dupclass", [](json& j) { j["classes"][2]["id"] = 1; }, {"class 1", "listed twice"});
  expect_rejected("unmapped", [](json& j) { j["classes"].erase(2); }, {"node 3 'a2'", "no class maps to"});
  expect_rejected("leafnotnode", [](json& j) { j["classes"][2]["leaf"] = 77; }, {"class 5 'y'", "leaf 77 is not a node"});
  expect_rejected("leafinternal", [](json& j) { j["classes"][2]["leaf"] = 0; }, {"class 5 'y'", "node 0 'a'", "not a leaf"});
  expect_rejected("negclass", [](json& j) { j["classes"][2]["id"] = -4; }, {"class -4", "out of range"});
  expect_rejected("noclasses", [](json& j) { j["classes"] = json::array(); }, {"no classes"});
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
