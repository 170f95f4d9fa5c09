#pragma once
// Which compiled variant of the float blends runs: the best the processor supports, or the
// one named by the HIERSLAM_SIMD environment variable (sse2, avx2, avx512) for comparisons.
#include <string>
#include <vector>

namespace hierslam::cpu {

/// Variants this build has and this processor runs, best first.
std::vector<std::string> available_blend_variants();
/// The variant in use.
std::string blend_variant();
/// Forces a variant (tests); throws hierslam::Error if it is not available.
void set_blend_variant(const std::string& name);

}  // namespace hierslam::cpu
