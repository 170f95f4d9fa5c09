#include <hierslam/class_list.h>
#include <hierslam/error.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

namespace hierslam {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, '\t')) out.push_back(trim(cell));
  return out;
}

std::vector<ClassInfo> read_plain(std::istream& in) {
  std::vector<ClassInfo> classes{{0, "void"}};
  std::string line;
  while (std::getline(in, line)) {
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    classes.push_back({static_cast<int>(classes.size()), line});
  }
  return classes;
}

std::vector<ClassInfo> read_info_semantic(std::istream& in, const std::string& path) {
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw Error(path + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("classes") || !j["classes"].is_array())
    throw Error(path + ": expected an object with a \"classes\" array (Replica info_semantic.json)");
  std::vector<ClassInfo> classes;
  for (const auto& c : j["classes"]) {
    if (!c.is_object() || !c.contains("id") || !c.contains("name") || !c["id"].is_number_integer() ||
        !c["name"].is_string())
      throw Error(path + ": every entry of \"classes\" needs an integer \"id\" and a string \"name\"");
    classes.push_back({c["id"].get<int>(), c["name"].get<std::string>()});
  }
  return classes;
}

std::vector<ClassInfo> read_scannet_tsv(std::istream& in, const std::string& path) {
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty file");
  const auto header = split_tabs(line);
  const auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw Error(path + ": no \"" + name + "\" column in the header");
    return static_cast<size_t>(it - header.begin());
  };
  const size_t id_col = col("id"), name_col = col("raw_category");
  std::map<int, std::string> by_id;  // first row of each raw id names the class
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (trim(line).empty()) continue;
    const auto cells = split_tabs(line);
    if (cells.size() <= std::max(id_col, name_col))
      throw Error(path + ": row " + std::to_string(row) + " has too few columns");
    int id = 0;
    try {
      size_t used = 0;
      id = std::stoi(cells[id_col], &used);
      if (used != cells[id_col].size()) throw std::invalid_argument("trailing text");
    } catch (const std::exception&) {
      throw Error(path + ": row " + std::to_string(row) + ": id \"" + cells[id_col] +
                  "\" is not an integer");
    }
    by_id.emplace(id, cells[name_col]);
  }
  std::vector<ClassInfo> classes;
  for (const auto& [id, name] : by_id) classes.push_back({id, name});
  return classes;
}

}  // namespace

std::vector<ClassInfo> read_class_list(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open class list");
  std::vector<ClassInfo> classes;
  if (ends_with(path, ".json"))
    classes = read_info_semantic(in, path);
  else if (ends_with(path, ".tsv"))
    classes = read_scannet_tsv(in, path);
  else
    classes = read_plain(in);

  std::sort(classes.begin(), classes.end(),
            [](const ClassInfo& a, const ClassInfo& b) { return a.id < b.id; });
  std::set<int> ids;
  for (const auto& c : classes) {
    if (c.id < 0) throw Error(path + ": negative class id " + std::to_string(c.id));
    if (!ids.insert(c.id).second) throw Error(path + ": class id " + std::to_string(c.id) + " appears twice");
    if (c.name.empty()) throw Error(path + ": class id " + std::to_string(c.id) + " has no name");
  }
  if (classes.empty() || (classes.size() == 1 && classes[0].id == 0))
    throw Error(path + ": no classes in the list");
  if (classes.front().id != 0) classes.insert(classes.begin(), ClassInfo{0, "void"});
  return classes;
}

std::vector<ClassInfo> builtin_replica_classes() {
  // Replica's 101 class names (ids 1..101, as in its info_semantic.json), void first.
  static const char* names[] = {
      "backpack", "base-cabinet", "basket", "bathtub", "beam", "beanbag", "bed", "bench", "bike",
      "bin", "blanket", "blinds", "book", "bottle", "box", "bowl", "camera", "cabinet", "candle",
      "chair", "chopping-board", "clock", "cloth", "clothing", "coaster", "comforter",
      "computer-keyboard", "cup", "cushion", "curtain", "ceiling", "cooktop", "countertop", "desk",
      "desk-organizer", "desktop-computer", "door", "exercise-ball", "faucet", "floor", "handbag",
      "hair-dryer", "handrail", "indoor-plant", "knife-block", "kitchen-utensil", "lamp", "laptop",
      "major-appliance", "mat", "microwave", "monitor", "mouse", "nightstand", "pan", "panel",
      "paper-towel", "phone", "picture", "pillar", "pillow", "pipe", "plant-stand", "plate", "pot",
      "rack", "refrigerator", "remote-control", "scarf", "sculpture", "shelf", "shoe",
      "shower-stall", "sink", "small-appliance", "sofa", "stair", "stool", "switch", "table",
      "table-runner", "tablet", "tissue-paper", "toilet", "toothbrush", "towel", "tv-screen",
      "tv-stand", "umbrella", "utensil-holder", "vase", "vent", "wall", "wall-cabinet",
      "wall-plug", "wardrobe", "window", "rug", "logo", "bag", "set-of-clothing"};
  std::vector<ClassInfo> classes{{0, "void"}};
  for (const char* n : names) classes.push_back({static_cast<int>(classes.size()), n});
  return classes;
}

}  // namespace hierslam
