hierslam_add_layer(core se3.cpp camera.cpp gaussian_map.cpp interrupt.cpp environment.cpp
  simd_variants.cpp)
target_link_libraries(hierslam_core PUBLIC Eigen3::Eigen)
