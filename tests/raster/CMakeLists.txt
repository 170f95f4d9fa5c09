hierslam_add_test(test_raster raster test_forward.cpp test_gradients.cpp test_sort.cpp test_pose_jacobian.cpp)

if(HIERSLAM_WITH_VULKAN)
  # Every gradient and the pose Jacobian of the Vulkan backend against the CPU backend.
  hierslam_add_test(test_vulkan_gradients raster test_vulkan_gradients.cpp)
endif()

# The Vulkan backend's tests (names contain "vulkan"; they skip without a Vulkan device).
if(HIERSLAM_WITH_VULKAN)
  hierslam_add_test(test_raster_vulkan raster test_vulkan_host.cpp test_vulkan_sort.cpp test_vulkan_forward.cpp)
endif()
