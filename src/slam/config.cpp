// SLAM configs as JSON. Every key is optional (the defaults are the reference's Replica
// values, slam.h); an unknown key, a wrong type or an out-of-range value is an error that
// names the file and the key, so a typo never silently falls back to a default.
#include <hierslam/error.h>
#include <hierslam/slam.h>

#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

namespace hierslam {
namespace {

using nlohmann::json;

// One table of keys per section: name -> how to read it into the config and write it back.
struct Field {
  std::function<void(const json&, const std::string& key)> read;
  std::function<json()> write;
};

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error(file_ + ": " + key + ": " + what);
  }

  Field number(double& target, double lo, double hi) {
    return {[this, &target, lo, hi](const json& v, const std::string& key) {
              if (!v.is_number()) fail(key, "expected a number, got " + v.dump());
              const double x = v.get<double>();
              if (!(x >= lo && x <= hi))
                fail(key, std::to_string(x) + " is outside [" + std::to_string(lo) + ", " +
                              std::to_string(hi) + "]");
              target = x;
            },
            [&target] { return json(target); }};
  }
  Field integer(int& target, int lo, int hi) {
    return {[this, &target, lo, hi](const json& v, const std::string& key) {
              if (!v.is_number_integer()) fail(key, "expected an integer, got " + v.dump());
              const long long x = v.get<long long>();
              if (x < lo || x > hi)
                fail(key, std::to_string(x) + " is outside [" + std::to_string(lo) + ", " +
                              std::to_string(hi) + "]");
              target = int(x);
            },
            [&target] { return json(target); }};
  }
  Field boolean(bool& target) {
    return {[this, &target](const json& v, const std::string& key) {
              if (!v.is_boolean()) fail(key, "expected true or false, got " + v.dump());
              target = v.get<bool>();
            },
            [&target] { return json(target); }};
  }
  Field seed(uint64_t& target) {
    return {[this, &target](const json& v, const std::string& key) {
              if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0))
                fail(key, "expected a non-negative integer, got " + v.dump());
              target = v.get<uint64_t>();
            },
            [&target] { return json(target); }};
  }
  Field choice(std::string& target, std::vector<std::string> choices) {
    return {[this, &target, choices](const json& v, const std::string& key) {
              if (!v.is_string()) fail(key, "expected a string, got " + v.dump());
              const std::string s = v.get<std::string>();
              for (const auto& c : choices)
                if (s == c) {
                  target = s;
                  return;
                }
              std::string list;
              for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
              fail(key, "'" + s + "' is not one of: " + list);
            },
            [&target] { return json(target); }};
  }
  Field int_list(std::vector<int>& target) {
    return {[this, &target](const json& v, const std::string& key) {
              if (!v.is_array()) fail(key, "expected a list of integers, got " + v.dump());
              std::vector<int> out;
              for (const auto& x : v) {
                if (!x.is_number_integer() || x.get<long long>() < 0)
                  fail(key, "expected non-negative integers, got " + x.dump());
                out.push_back(x.get<int>());
              }
              target = out;
            },
            [&target] { return json(target); }};
  }

 private:
  std::string file_;
};

using Section = std::map<std::string, Field>;

std::map<std::string, Section> schema(SlamConfig& c, Reader& r) {
  TrackingConfig& t = c.tracking;
  MappingConfig& m = c.mapping;
  std::map<std::string, Section> s;
  s["tracking"] = {
      {"optimizer", r.choice(t.optimizer, {"adam", "ceres", "gn"})},
      {"iterations", r.integer(t.iterations, 0, 100000)},
      {"depth_weight", r.number(t.depth_weight, 0, 1e6)},
      {"color_weight", r.number(t.color_weight, 0, 1e6)},
      {"silhouette_threshold", r.number(t.silhouette_threshold, 0, 1)},
      {"lr_translation", r.number(t.lr_translation, 0, 10)},
      {"lr_rotation", r.number(t.lr_rotation, 0, 10)},
      {"robust_scale", r.number(t.robust_scale, 1e-9, 1e6)},
      {"pyramid_levels", r.integer(t.pyramid_levels, 0, 6)},
      {"pixel_stride", r.integer(t.pixel_stride, 1, 64)},
      {"align", r.boolean(t.align)},
      {"align_levels", r.integer(t.align_levels, 1, 6)},
      {"align_iterations", r.integer(t.align_iterations, 0, 1000)},
      {"align_max_depth_diff", r.number(t.align_max_depth_diff, 1e-6, 100)},
      {"min_visible_fraction", r.number(t.min_visible_fraction, 0, 1)},
      {"loss_jump", r.number(t.loss_jump, 1, 1e9)},
  };
  s["mapping"] = {
      {"iterations", r.integer(m.iterations, 0, 100000)},
      {"first_frame_iterations", r.integer(m.first_frame_iterations, 0, 100000)},
      {"map_every", r.integer(m.map_every, 1, 100000)},
      {"keyframe_every", r.integer(m.keyframe_every, 1, 100000)},
      {"window", r.integer(m.window, 2, 10000)},
      {"overlap_pixels", r.integer(m.overlap_pixels, 1, 10000000)},
      {"overlap_border", r.integer(m.overlap_border, 0, 10000)},
      {"keyframe_memory_mb", r.number(m.keyframe_memory_mb, 0, 1e9)},  // 0: no budget
      {"lr_means", r.number(m.learning_rates.means, 0, 10)},
      {"lr_colors", r.number(m.learning_rates.colors, 0, 10)},
      {"lr_opacity", r.number(m.learning_rates.opacity, 0, 10)},
      {"lr_log_radii", r.number(m.learning_rates.log_radii, 0, 10)},
      {"lr_semantics", r.number(m.learning_rates.semantics, 0, 10)},
      {"depth_weight", r.number(m.loss.depth, 0, 1e6)},
      {"color_weight", r.number(m.loss.color, 0, 1e6)},
      {"ssim_weight", r.number(m.loss.ssim, 0, 1)},
      {"semantic_weight", r.number(m.loss.semantic, 0, 1e6)},
      {"semantic_pixels", r.integer(m.semantic_pixels, 0, 1 << 30)},  // 0: every pixel
      {"semantic_every", r.integer(m.semantic_every, 1, 100000)},
      {"semantic_init", r.choice(m.semantic_init, {"random", "labels"})},
      {"densify_silhouette", r.number(m.densify_silhouette, 0, 1)},
      {"densify_depth_factor", r.number(m.densify_depth_factor, 0, 1e9)},
      {"prune_opacity", r.number(m.prune_opacity, 0, 1)},
      {"prune_radius_factor", r.number(m.prune_radius_factor, 0, 1e9)},
      {"prune_iterations", r.int_list(m.prune_iterations)},
  };
  s["data"] = {
      {"downscale", r.number(c.downscale, 0.01, 1)},
      {"crop_edge", r.integer(c.crop_edge, 0, 10000)},
      {"eval_every", r.integer(c.eval_every, 1, 100000)},
  };
  s["run"] = {
      {"checkpoint_every", r.integer(c.checkpoint_every, 0, 100000000)},
      {"seed", r.seed(c.seed)},
  };
  return s;
}

}  // namespace

namespace {

// Fills a default config from parsed JSON; `path` names the source in every message.
SlamConfig config_from_json(const json& j, const std::string& path) {
  if (!j.is_object()) throw Error(path + ": expected a JSON object of sections");
  SlamConfig config;
  config.source = path;
  Reader reader(path);
  auto sections = schema(config, reader);
  for (const auto& [name, body] : j.items()) {
    if (name == "comment" || name == "profile") continue;  // free text for people
    const auto sec = sections.find(name);
    if (sec == sections.end()) {
      std::string known;
      for (const auto& [n, _] : sections) known += (known.empty() ? "" : ", ") + n;
      throw Error(path + ": unknown section '" + name + "' (sections: " + known + ")");
    }
    if (!body.is_object()) throw Error(path + ": section '" + name + "' must be an object");
    for (const auto& [key, value] : body.items()) {
      const auto f = sec->second.find(key);
      if (f == sec->second.end()) {
        std::string known;
        for (const auto& [n, _] : sec->second) known += (known.empty() ? "" : ", ") + n;
        throw Error(path + ": unknown key '" + name + "." + key + "' (keys of " + name + ": " +
                    known + ")");
      }
      f->second.read(value, name + "." + key);
    }
  }
  if (config.mapping.window < 2)
    throw Error(path + ": mapping.window must be at least 2 (the last keyframe and the frame)");
  return config;
}

}  // namespace

SlamConfig load_slam_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open config file");
  json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw Error(path + ": not valid JSON (" + e.what() + ")");
  }
  return config_from_json(j, path);
}

SlamConfig parse_slam_config(const std::string& text, const std::string& name) {
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception& e) {
    throw Error(name + ": not valid JSON (" + e.what() + ")");
  }
  SlamConfig config = config_from_json(j, name);
  config.source = "";
  return config;
}

std::string slam_config_to_json(const SlamConfig& config) {
  SlamConfig copy = config;
  Reader reader(config.source);
  json j;
  for (auto& [name, section] : schema(copy, reader))
    for (auto& [key, field] : section) j[name][key] = field.write();
  return j.dump(2);
}

}  // namespace hierslam
