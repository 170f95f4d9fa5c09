// Folder helpers shared by the dataset indexers.
#include "io/dataset_common.h"

#include <algorithm>
#include <cctype>

namespace hierslam::io {

namespace fs = std::filesystem;

std::vector<NumberedFile> numbered_files(const fs::path& dir, const std::string& prefix,
                                         const std::string& extension) {
  std::vector<NumberedFile> files;
  if (!fs::is_directory(dir)) return files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    if (name.size() <= prefix.size() + extension.size()) continue;
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    if (name.compare(name.size() - extension.size(), extension.size(), extension) != 0) continue;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - extension.size());
    // (More than 18 digits would not fit a long: such a name is no frame number.)
    if (digits.size() > 18 ||
        !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c); }))
      continue;
    files.push_back({std::stol(digits), entry.path()});
  }
  // Directory order is arbitrary; the name breaks ties ("01.jpg" and "1.jpg") deterministically.
  std::sort(files.begin(), files.end(), [](const NumberedFile& a, const NumberedFile& b) {
    return a.number != b.number ? a.number < b.number : a.path < b.path;
  });
  return files;
}

void require_consecutive(const std::vector<NumberedFile>& files, const fs::path& dir,
                         const std::function<std::string(long)>& name_of) {
  for (size_t i = 1; i < files.size(); ++i) {
    if (files[i].number == files[i - 1].number)
      throw Error(files[i].path.string() + ": frame " + std::to_string(files[i].number) +
                  " is there twice (also as " + files[i - 1].path.filename().string() + ")");
    if (files[i].number != files[i - 1].number + 1)
      throw Error((dir / name_of(files[i - 1].number + 1)).string() + ": missing (the sequence has frames " +
                  std::to_string(files.front().number) + " to " + std::to_string(files.back().number) +
                  ", and each needs its files)");
  }
}

std::optional<fs::path> first_existing_file(const std::vector<fs::path>& candidates) {
  for (const fs::path& p : candidates)
    if (fs::is_regular_file(p)) return p;
  return std::nullopt;
}

Error missing_sequence_error(const std::string& kind, const fs::path& sequence_dir,
                             const std::string& layout) {
  std::string fetch;
  if (kind == "replica")
    fetch = "scripts/get_dataset.sh replica";
  else if (kind == "tum" || kind == "icl")
    fetch = "scripts/get_dataset.sh " + kind + " " + sequence_dir.filename().string();
  std::string message = kind + ": no sequence at " + sequence_dir.string() + "; expected " + layout;
  if (!fetch.empty()) message += "; fetch it with: " + fetch;
  return Error(message);
}

}  // namespace hierslam::io
