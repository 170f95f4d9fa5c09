// The SIMD variant names and the processor check shared by the blends and the SSIM filter.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/simd_variants.h"

using namespace hierslam;

TEST(SimdVariants, TheBaselineIsLastAndAlwaysSupported) {
  const std::vector<std::string>& names = simd::variants();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.back(), "sse2");
  EXPECT_TRUE(simd::supported("sse2"));
}

TEST(SimdVariants, AnUnknownNameIsNotSupported) {
  EXPECT_FALSE(simd::supported("avx9000"));
  EXPECT_FALSE(simd::supported(""));
}

TEST(SimdVariants, TheDefaultIsASupportedVariant) {
  const std::string& chosen = simd::default_variant();
  EXPECT_TRUE(simd::supported(chosen));
  const std::vector<std::string>& names = simd::variants();
  EXPECT_NE(std::find(names.begin(), names.end(), chosen), names.end());
}
