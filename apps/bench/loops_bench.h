#pragma once
// hierslam_bench loops: the cost of a mapping and a tracking iteration per backend and loop.
namespace hierslam::bench {
int run_loops_bench(int argc, char** argv);
}
