# The training layer: what optimises the map and the pose with the rasterizer's passes. The
# map optimizer and the pose objective behind one interface each (map_optimizer.h,
# pose_objective.h), their host implementations on src/losses and src/optim (host/), the
# Vulkan backend's device loops with their losses, Adam and compaction (vulkan/), and the
# semantic term (semantic_term.h).
hierslam_add_layer(train
  host_loops.cpp
  semantic_term.cpp
  map_optimizer.cpp
  pose_objective.cpp
  host/host_map_optimizer.cpp
  host/host_pose_objective.cpp
  host/tracking_loss.cpp)
target_link_libraries(hierslam_train PUBLIC hierslam_core hierslam_raster hierslam_semantics
  PRIVATE hierslam_losses hierslam_optim OpenMP::OpenMP_CXX)

if(HIERSLAM_WITH_VULKAN)
  # The device loops use the Vulkan backend's private host layer (src/raster/vulkan/); their
  # shaders are embedded with the others in hierslam_raster.
  file(GLOB hierslam_train_vulkan_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vulkan/*.cpp)
  target_sources(hierslam_train PRIVATE ${hierslam_train_vulkan_sources})
  target_include_directories(hierslam_train PRIVATE ${Vulkan_INCLUDE_DIRS})
  target_link_libraries(hierslam_train PRIVATE glm::glm)
endif()
