// The tree file (docs/formats.md "Class-tree file"): JSON in, the file's own rules, then
// ClassTree::build's checks; messages that name the file and the node or class at fault.
// tests/semantics/tree_rules.json is the table of rules that this and Python's check_tree
// are both tested on.
#include <hierslam/error.h>
#include <hierslam/semantics.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hierslam {

namespace {

using nlohmann::json;

// An integer field of entry `what` (e.g. "nodes[3]"); throws naming it when absent or not one.
int int_field(const json& entry, const char* key, const std::string& what, const std::string& source) {
  auto it = entry.find(key);
  if (it == entry.end() || !it->is_number_integer())
    throw Error(source + ": " + what + ": `" + key + "` must be an integer");
  const auto v = it->get<long long>();
  if (v < -2147483647LL || v > 2147483647LL) throw Error(source + ": " + what + ": `" + key + "` out of range");
  return static_cast<int>(v);
}

std::string string_field(const json& entry, const char* key, const std::string& what, const std::string& source) {
  auto it = entry.find(key);
  if (it == entry.end() || !it->is_string()) throw Error(source + ": " + what + ": `" + key + "` must be a string");
  return it->get<std::string>();
}

const json& array_field(const json& doc, const char* key, const std::string& source) {
  auto it = doc.find(key);
  if (it == doc.end() || !it->is_array()) throw Error(source + ": `" + key + "` must be an array");
  return *it;
}

std::string describe(const TreeNode& n) { return "node " + std::to_string(n.id) + " '" + n.name + "'"; }

// Names compare without ASCII case: "Chair" and "chair" are one name.
std::string name_key(const std::string& name) {
  std::string key = name;
  for (char& c : key)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return key;
}

// What a file must hold beyond what build() checks on any tree (a tree built in code may
// number its nodes freely): node i has id i and its parent is listed before it (so there is no
// cycle to look for), and node names are unique, except for a node continuing as the single
// child of a node of its own name (a class that needs fewer levels than the tree).
void check_file_rules(const std::vector<TreeNode>& nodes, const std::string& source) {
  const int N = static_cast<int>(nodes.size());
  for (int i = 0; i < N; ++i) {
    const TreeNode& n = nodes[i];
    if (n.id != i)
      throw Error(source + ": " + describe(n) + " at position " + std::to_string(i) +
                  " (node ids are their positions: expected id " + std::to_string(i) + ")");
    if (n.parent >= N)
      throw Error(source + ": " + describe(n) + ": parent " + std::to_string(n.parent) + " does not exist");
    if (n.parent >= i)
      throw Error(source + ": " + describe(n) + ": parent " + std::to_string(n.parent) +
                  " is listed after it (parents come first)");
  }
  std::vector<int> children(N, 0);
  for (const TreeNode& n : nodes)
    if (n.parent >= 0) ++children[n.parent];
  std::map<std::string, int> first_use;
  for (const TreeNode& n : nodes) {
    const std::string key = name_key(n.name);
    const bool continues_parent = n.parent >= 0 && children[n.parent] == 1 && name_key(nodes[n.parent].name) == key;
    const auto [it, fresh] = first_use.emplace(key, n.id);
    if (!fresh && !continues_parent)
      throw Error(source + ": " + describe(n) + ": name already used by " + describe(nodes[it->second]));
  }
}

}  // namespace

ClassTree ClassTree::parse(const std::string& json_text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::exception& e) {
    throw Error(source + ": not valid JSON: " + e.what());
  }
  if (!doc.is_object()) throw Error(source + ": not a tree file (the top level must be an object)");
  if (doc.value("format", json()) != "hierslam-tree")
    throw Error(source + ": not a tree file (`format` must be \"hierslam-tree\")");
  if (!doc.contains("version") || !doc["version"].is_number_integer() || doc["version"].get<long long>() != 1)
    throw Error(source + ": unsupported tree file version " +
                (doc.contains("version") ? doc["version"].dump() : std::string("(missing)")) + " (this reads 1)");

  std::vector<int> levels;
  const json& jl = array_field(doc, "levels", source);
  for (size_t l = 0; l < jl.size(); ++l) {
    if (!jl[l].is_number_integer() || jl[l].get<long long>() < 1 || jl[l].get<long long>() > 1000000)
      throw Error(source + ": levels[" + std::to_string(l) + "] must be a positive integer");
    levels.push_back(jl[l].get<int>());
  }
  if (levels.empty()) throw Error(source + ": `levels` is empty");

  std::vector<TreeNode> nodes;
  const json& jn = array_field(doc, "nodes", source);
  for (size_t i = 0; i < jn.size(); ++i) {
    const std::string what = "nodes[" + std::to_string(i) + "]";
    if (!jn[i].is_object()) throw Error(source + ": " + what + " must be an object");
    TreeNode n;
    n.id = int_field(jn[i], "id", what, source);
    const std::string named = "node " + std::to_string(n.id);
    n.name = string_field(jn[i], "name", named, source);
    n.level = int_field(jn[i], "level", named, source);
    n.index = int_field(jn[i], "index", named, source);
    auto p = jn[i].find("parent");
    if (p == jn[i].end()) throw Error(source + ": " + named + ": `parent` is missing (null for a top node)");
    if (p->is_null()) {
      n.parent = -1;
    } else {
      n.parent = int_field(jn[i], "parent", named, source);
      if (n.parent < 0) throw Error(source + ": " + named + ": parent " + std::to_string(n.parent) + " does not exist");
    }
    nodes.push_back(std::move(n));
  }

  std::vector<TreeClass> classes;
  const json& jc = array_field(doc, "classes", source);
  for (size_t i = 0; i < jc.size(); ++i) {
    const std::string what = "classes[" + std::to_string(i) + "]";
    if (!jc[i].is_object()) throw Error(source + ": " + what + " must be an object");
    TreeClass c;
    c.id = int_field(jc[i], "id", what, source);
    const std::string named = "class " + std::to_string(c.id);
    c.name = string_field(jc[i], "name", named, source);
    c.leaf = int_field(jc[i], "leaf", named, source);
    classes.push_back(std::move(c));
  }

  std::string name = doc.contains("name") && doc["name"].is_string() ? doc["name"].get<std::string>() : "tree";
  check_file_rules(nodes, source);
  ClassTree tree = build(std::move(nodes), std::move(classes), std::move(levels), std::move(name), source);
  // Void: every dataset's "no label" class has id 0, and a file always maps it.
  if (tree.class_index(0) < 0) throw Error(source + ": void (class 0) is not mapped to a leaf");
  return tree;
}

ClassTree ClassTree::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("tree file " + path + ": cannot be opened");
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), "tree file " + path);
}

}  // namespace hierslam
