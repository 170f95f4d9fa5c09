#pragma once
// The instruction-set variants of the CPU kernels that are built more than once (the blends,
// the SSIM window's weighted sums): their names, which ones this processor runs, and which one
// runs by default. One rule for all of them, so that HIERSLAM_SIMD picks the same everywhere.
#include <string>
#include <vector>

namespace hierslam::simd {

/// Every variant name, best first: "avx512", "avx2", "sse2" on x86-64 ("sse2" is the baseline
/// build); "sse2" alone elsewhere (the portable build keeps the name).
const std::vector<std::string>& variants();

/// Whether this processor runs the variant (false for an unknown name).
bool supported(const std::string& name);

/// The one HIERSLAM_SIMD names (hierslam::Error when this processor lacks it), else the best
/// supported. Read once.
const std::string& default_variant();

}  // namespace hierslam::simd
