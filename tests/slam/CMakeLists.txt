hierslam_add_test(test_slam slam test_tracking.cpp test_run.cpp)
target_link_libraries(test_slam PRIVATE hierslam_synth)
