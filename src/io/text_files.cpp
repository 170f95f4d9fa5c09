#include "io/text_files.h"

#include <hierslam/error.h>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace hierslam::io {

std::string file_line(const std::string& path, int line_no) {
  return path + ":" + std::to_string(line_no);
}

std::vector<std::string> split_words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

double parse_number(const std::string& word, const std::string& where) {
  // std::from_chars ignores the locale (strtod would read "0,5" under a German one), but does
  // not take a leading '+', which some writers emit.
  const char* begin = word.data();
  const char* end = word.data() + word.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0;
  const auto [stop, err] = std::from_chars(begin, end, value);
  if (err != std::errc() || stop != end || begin == end)
    throw Error(where + ": \"" + word + "\" is not a number");
  return value;
}

std::vector<TextLine> read_text_lines(const std::string& path, const std::string& what) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path + ": missing " + what + " (no such file)");
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open " + what);
  std::vector<TextLine> lines;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    std::vector<std::string> words = split_words(line);
    if (words.empty() || words[0][0] == '#') continue;
    lines.push_back({line_no, std::move(words)});
  }
  return lines;
}

std::vector<NumberLine> read_number_lines(const std::string& path, const std::string& what) {
  std::vector<NumberLine> out;
  for (const TextLine& line : read_text_lines(path, what)) {
    NumberLine numbers{line.line_no, {}};
    for (const std::string& w : line.words)
      numbers.values.push_back(parse_number(w, file_line(path, line.line_no)));
    out.push_back(std::move(numbers));
  }
  return out;
}

}  // namespace hierslam::io
