hierslam_add_test(test_raster raster test_forward.cpp test_gradients.cpp test_sort.cpp test_pose_jacobian.cpp)

if(HIERSLAM_WITH_VULKAN)
  # The device Adam against the CPU Adam of src/optim (the reference it mirrors).
  hierslam_add_test(test_vulkan_adam raster test_vulkan_adam.cpp)
  target_link_libraries(test_vulkan_adam PRIVATE hierslam_optim)
  # Device pruning (flags, scan, compaction of the map and the moments) against the host's.
  hierslam_add_test(test_vulkan_prune raster test_vulkan_prune.cpp)
  target_link_libraries(test_vulkan_prune PRIVATE hierslam_optim)
  # Every gradient and the pose Jacobian of the Vulkan backend against the CPU backend.
  hierslam_add_test(test_vulkan_gradients raster test_vulkan_gradients.cpp)
  # The mapping loss on the device against the CPU losses of src/losses (the reference).
  hierslam_add_test(test_vulkan_mapping_loss raster test_vulkan_mapping_loss.cpp)
  target_link_libraries(test_vulkan_mapping_loss PRIVATE hierslam_losses)
  # The hierarchical semantic loss on the device against semantic_loss() of src/semantics.
  hierslam_add_test(test_vulkan_semantic_loss raster test_vulkan_semantic_loss.cpp)
  target_link_libraries(test_vulkan_semantic_loss PRIVATE hierslam_semantics)
endif()

# The Vulkan backend's tests (names contain "vulkan"; they skip without a Vulkan device).
if(HIERSLAM_WITH_VULKAN)
  hierslam_add_test(test_raster_vulkan raster test_vulkan_host.cpp test_vulkan_sort.cpp test_vulkan_forward.cpp)
endif()
