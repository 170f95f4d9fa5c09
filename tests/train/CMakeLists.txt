# Tests of the training layer: the Vulkan device loops and their parts against the host
# references (they skip without a Vulkan device). The host loops are the references, and are
# exercised by every slam test.
# The semantic term's random pixel sets (mapping.semantic_pixels), against the masked loss.
hierslam_add_test(test_semantic_pixels train test_semantic_pixels.cpp)
if(HIERSLAM_WITH_VULKAN)
  # The device Adam against the CPU Adam of src/optim (the reference it mirrors).
  hierslam_add_test(test_vulkan_adam train test_vulkan_adam.cpp)
  target_link_libraries(test_vulkan_adam PRIVATE hierslam_optim)
  # Device pruning (flags, scan, compaction of the map and the moments) against the host's.
  hierslam_add_test(test_vulkan_prune train test_vulkan_prune.cpp)
  target_link_libraries(test_vulkan_prune PRIVATE hierslam_optim)
  # The mapping loss on the device against the CPU losses of src/losses (the reference).
  hierslam_add_test(test_vulkan_mapping_loss train test_vulkan_mapping_loss.cpp)
  target_link_libraries(test_vulkan_mapping_loss PRIVATE hierslam_losses)
  # The hierarchical semantic loss on the device against semantic_loss() of src/semantics.
  hierslam_add_test(test_vulkan_semantic_loss train test_vulkan_semantic_loss.cpp)
  # The device map optimizer (mapping on the Vulkan device) against the host loop on the CPU.
  hierslam_add_test(test_vulkan_mapping train test_vulkan_mapping.cpp)
  target_link_libraries(test_vulkan_mapping PRIVATE hierslam_slam hierslam_synth)
  # The device pose objective (tracking on the Vulkan device) against the host objective on the CPU.
  hierslam_add_test(test_vulkan_tracking train test_vulkan_tracking.cpp)
  target_link_libraries(test_vulkan_tracking PRIVATE hierslam_slam hierslam_synth)
endif()
