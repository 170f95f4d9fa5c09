# Tests of the io layer: dataset readers on generated fixtures and on the shared samples,
# trajectory files and the PLY map.
hierslam_add_test(test_io io
  test_replica.cpp
  test_scannet.cpp
  test_tum.cpp
  test_icl.cpp
  test_bad_input.cpp
  test_pose_policy.cpp
  test_trajectory_files.cpp
  test_map_ply.cpp
  test_intrinsics_files.cpp
  test_shared_samples.cpp)
# The fixtures are written with OpenCV.
target_link_libraries(test_io PRIVATE ${OpenCV_LIBS} hierslam_raster)  # the pose tests render with a reader's pose
target_include_directories(test_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
