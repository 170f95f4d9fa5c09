#pragma once
// `hierslam_bench semantics`: the time and storage of the semantic modes (semantics_bench.cpp).
namespace hierslam::bench {

int run_semantics_bench(int argc, char** argv);

}  // namespace hierslam::bench
