# Tests of the eval layer. read_tum_trajectory (io) reads the real TUM trajectories for the
# comparison with evo; the eval library itself uses core only.
hierslam_add_test(test_eval eval
  test_ate.cpp
  test_image_metrics.cpp
  test_semantics_schedule.cpp)
target_link_libraries(test_eval PRIVATE hierslam_io)
