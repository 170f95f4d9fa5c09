hierslam_add_test(test_slam slam test_map_init.cpp test_tracking.cpp test_run.cpp test_real_sequences.cpp
                  test_run_robustness.cpp test_checkpoint_files.cpp test_keyframe_store.cpp test_frame_log.cpp
                  test_live_map.cpp)
target_link_libraries(test_slam PRIVATE hierslam_synth ${OpenCV_LIBS})  # OpenCV: the tests break a depth image
target_include_directories(test_slam SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
hierslam_add_test(test_slam_ceres slam test_tracker_ceres.cpp)
target_link_libraries(test_slam_ceres PRIVATE hierslam_synth Ceres::ceres)  # the manifold header includes Ceres
hierslam_add_test(test_slam_align slam test_tracker_align.cpp)
target_link_libraries(test_slam_align PRIVATE hierslam_synth)
hierslam_add_test(test_slam_recovery slam test_tracking_recovery.cpp)
target_link_libraries(test_slam_recovery PRIVATE hierslam_synth)
if(HIERSLAM_WITH_VULKAN)
  # The Vulkan backend in a short SLAM run against the CPU backend (skips without a device).
  hierslam_add_test(test_vulkan_slam slam test_vulkan_slam.cpp)
  target_link_libraries(test_vulkan_slam PRIVATE hierslam_synth)
endif()
# The mapping window: the Gaussians in view only.
hierslam_add_test(test_slam_mapping slam test_mapping_window.cpp)
target_link_libraries(test_slam_mapping PRIVATE hierslam_synth)
