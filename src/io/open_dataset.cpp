// open_dataset: picks the indexer for the dataset kind.
#include <hierslam/dataset.h>
#include <hierslam/error.h>

#include "io/dataset_common.h"

namespace hierslam {

std::unique_ptr<Dataset> open_dataset(const std::string& kind, const std::string& data_root,
                                      const std::string& sequence, const DatasetOptions& options) {
  io::SequenceIndex index;
  if (kind == "replica")
    index = io::index_replica(data_root, sequence);
  else if (kind == "scannet")
    index = io::index_scannet(data_root, sequence);
  else if (kind == "tum")
    index = io::index_tum(data_root, sequence);
  else if (kind == "icl")
    index = io::index_icl(data_root, sequence);
  else
    throw Error("unknown dataset kind \"" + kind + "\"; the kinds are replica, scannet, tum, icl");
  return io::make_file_dataset(std::move(index), options);
}

}  // namespace hierslam
