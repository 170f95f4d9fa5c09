#pragma once
// The SPIR-V of every shader in shaders/ (and of each variant in shaders/variants.cmake),
// compiled by glslangValidator at build time and embedded in the library.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hierslam::vk {

struct SpirvBlob {
  const char* name;  ///< the .comp file's stem, or the variant's name
  const uint32_t* words;
  size_t count;      ///< number of 32-bit words
};

/// The embedded shader called `name`; throws hierslam::Error listing the names if none.
const SpirvBlob& find_spirv(const std::string& name);
/// Every embedded shader (generated file).
const std::vector<SpirvBlob>& all_spirv();

}  // namespace hierslam::vk
