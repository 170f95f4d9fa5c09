#pragma once
// hierslam_bench mapping: the cost of a mapping iteration per backend and loop.
namespace hierslam::bench {
int run_mapping_bench(int argc, char** argv);
}
