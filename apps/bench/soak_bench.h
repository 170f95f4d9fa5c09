#pragma once
// hierslam_bench soak: peak memory over a long generated sequence with a keyframe budget.
namespace hierslam::bench {
int run_soak_bench(int argc, char** argv);
}
