#pragma once
// A small command-line parser shared by the apps: `--name value` flags and `--switch`es, each
// with help text; `--help` prints them; an unknown flag or a bad value is an error naming it.
#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace hierslam::cli {

class Parser {
 public:
  Parser(std::string program, std::string summary)
      : program_(std::move(program)), summary_(std::move(summary)) {}

  /// A flag that takes a value; `value_name` shows in the help ("--width W").
  void option(const std::string& name, const std::string& value_name, const std::string& help,
              const std::string& default_value = "", bool required = false) {
    specs_.push_back({name, value_name, help, default_value, required, false});
  }
  /// A flag without a value.
  void flag(const std::string& name, const std::string& help) {
    specs_.push_back({name, "", help, "", false, true});
  }
  /// One positional word before the flags (e.g. `hierslam_bench raster`), with its choices.
  void command(const std::vector<std::string>& choices, const std::string& help) {
    commands_ = choices;
    command_help_ = help;
  }

  /// Parses argv; prints help and exits 0 on --help, prints the problem and exits 2 on an error.
  void parse(int argc, char** argv) {
    int i = 1;
    if (!commands_.empty()) {
      if (argc < 2 || std::string(argv[1]).rfind("--", 0) == 0) {
        if (argc >= 2 && std::string(argv[1]) == "--help") usage(0);
        fail("missing command (one of: " + join(commands_) + ")");
      }
      command_ = argv[1];
      if (std::find(commands_.begin(), commands_.end(), command_) == commands_.end())
        fail("unknown command '" + command_ + "' (one of: " + join(commands_) + ")");
      i = 2;
    }
    for (; i < argc; ++i) {
      std::string arg = argv[i];
      if (arg == "--help" || arg == "-h") usage(0);
      std::string value;
      bool has_value = false;
      if (const auto eq = arg.find('='); eq != std::string::npos && arg.rfind("--", 0) == 0) {
        value = arg.substr(eq + 1);
        arg = arg.substr(0, eq);
        has_value = true;
      }
      const Spec* spec = find(arg);
      if (!spec) fail("unknown option '" + arg + "'");
      if (spec->is_switch) {
        if (has_value) fail("option " + arg + " takes no value");
        values_[spec->name] = "1";
        continue;
      }
      if (!has_value) {
        if (i + 1 >= argc) fail("option " + arg + " needs a value (" + spec->value_name + ")");
        value = argv[++i];
      }
      values_[spec->name] = value;
    }
    for (const auto& s : specs_)
      if (s.required && !values_.count(s.name)) fail("option " + s.name + " is required");
  }

  const std::string& command() const { return command_; }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::string get(const std::string& name) const {
    if (auto it = values_.find(name); it != values_.end()) return it->second;
    return find(name) ? find(name)->default_value : std::string();
  }
  bool get_switch(const std::string& name) const { return has(name); }
  /// The integer value of `name`, which must lie in [min, max] (by default what an int holds,
  /// so that a cast to int never wraps), else a usage error naming the flag and the range.
  long get_int(const std::string& name, long min = INT_MIN, long max = INT_MAX) const {
    const std::string v = get(name);
    char* end = nullptr;
    errno = 0;
    const long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end) fail("option " + name + " needs an integer, got '" + v + "'");
    if (errno == ERANGE || x < min || x > max)
      fail("option " + name + " must be in " + std::to_string(min) + " .. " + std::to_string(max) +
           ", got " + v);
    return x;
  }
  double get_double(const std::string& name) const {
    const std::string v = get(name);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end) fail("option " + name + " needs a number, got '" + v + "'");
    return x;
  }

  [[noreturn]] void fail(const std::string& message) const {
    std::cerr << program_ << ": " << message << "\n(see " << program_ << " --help)\n";
    std::exit(2);
  }

 private:
  struct Spec {
    std::string name, value_name, help, default_value;
    bool required, is_switch;
  };
  const Spec* find(const std::string& name) const {
    for (const auto& s : specs_)
      if (s.name == name) return &s;
    return nullptr;
  }
  static std::string join(const std::vector<std::string>& v) {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
    return out;
  }
  [[noreturn]] void usage(int code) const {
    std::ostringstream o;
    o << "usage: " << program_ << (commands_.empty() ? "" : " COMMAND") << " [options]\n"
      << summary_ << "\n";
    if (!commands_.empty()) o << "\ncommands: " << join(commands_) << "\n  " << command_help_ << "\n";
    o << "\noptions:\n";
    for (const auto& s : specs_) {
      std::string left = "  " + s.name + (s.value_name.empty() ? "" : " " + s.value_name);
      if (left.size() < 26) left.resize(26, ' ');
      o << left << " " << s.help;
      if (!s.default_value.empty()) o << " (default: " << s.default_value << ")";
      if (s.required) o << " (required)";
      o << "\n";
    }
    o << "  --help                   this text\n";
    std::cout << o.str();
    std::exit(code);
  }

  std::string program_, summary_, command_help_, command_;
  std::vector<std::string> commands_;
  std::vector<Spec> specs_;
  std::map<std::string, std::string> values_;
};

}  // namespace hierslam::cli
