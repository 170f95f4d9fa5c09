#pragma once
// Class lists: the dataset's class ids and names. Id 0 is void.
#include <string>
#include <vector>

namespace hierslam {

struct ClassInfo {
  int id = 0;
  std::string name;
};

/// Reads a class list from
///  - a plain text file, one name a line: ids 1..K in file order, void 0 added in front;
///  - a Replica `info_semantic.json` (its `classes` array of {id, name}); void 0 added if absent;
///  - a ScanNet `scannetv2-labels.combined.tsv`: one class per distinct raw `id` (rows sharing
///    an id are one class; the first row's `raw_category` names it), void 0 added in front.
/// The kind is chosen by the file name (.json, .tsv, anything else = plain list).
/// Sorted by id; throws hierslam::Error naming the file on a missing file, bad syntax,
/// a duplicate id or an empty list.
std::vector<ClassInfo> read_class_list(const std::string& path);

/// The built-in Replica-like list used by the generator by default (void + 101 classes).
std::vector<ClassInfo> builtin_replica_classes();

}  // namespace hierslam
