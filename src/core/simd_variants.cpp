#include "core/simd_variants.h"

#include <hierslam/error.h>

#include "core/environment.h"

namespace hierslam::simd {

#if defined(__x86_64__) || defined(__i386__)
#define HS_X86_CPU 1
#endif

const std::vector<std::string>& variants() {
#if HS_X86_CPU
  static const std::vector<std::string> names = {"avx512", "avx2", "sse2"};
#else
  static const std::vector<std::string> names = {"sse2"};
#endif
  return names;
}

bool supported(const std::string& name) {
#if HS_X86_CPU
  __builtin_cpu_init();
  if (name == "avx512") return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
  if (name == "avx2") return __builtin_cpu_supports("avx2");
#endif
  return name == "sse2";
}

const std::string& default_variant() {
  static const std::string chosen = [] {
    if (const std::string asked = env::text("HIERSLAM_SIMD"); !asked.empty()) {
      if (supported(asked)) return asked;
      throw Error("HIERSLAM_SIMD=" + asked + ": not available on this processor");
    }
    for (const std::string& name : variants())
      if (supported(name)) return name;
    return variants().back();
  }();
  return chosen;
}

}  // namespace hierslam::simd
