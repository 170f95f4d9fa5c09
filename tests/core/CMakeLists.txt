hierslam_add_test(test_core core test_se3.cpp test_gaussian_map.cpp test_simd_variants.cpp)
