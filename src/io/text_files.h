#pragma once
// Plain-text files of numbers (trajectories, matrices, timestamp lists), read line by line so
// that every error can say "file:line".
#include <string>
#include <vector>

namespace hierslam::io {

/// "path:line", the prefix of every error about one line of a text file.
std::string file_line(const std::string& path, int line_no);

/// The line's whitespace-separated words.
std::vector<std::string> split_words(const std::string& line);

/// Parses a whole word as a number ("nan", "inf" and "-inf" included); throws naming
/// `where` when it is not one.
double parse_number(const std::string& word, const std::string& where);

/// A line of a text file: its 1-based number and its words.
struct TextLine {
  int line_no = 0;
  std::vector<std::string> words;
};

/// The lines of a text file that hold something: blank lines and lines starting with '#' are
/// skipped. Throws naming the file when it cannot be opened.
std::vector<TextLine> read_text_lines(const std::string& path, const std::string& what);

/// A line of numbers: its 1-based number and its values.
struct NumberLine {
  int line_no = 0;
  std::vector<double> values;
};

/// read_text_lines with every word parsed as a number.
std::vector<NumberLine> read_number_lines(const std::string& path, const std::string& what);

}  // namespace hierslam::io
