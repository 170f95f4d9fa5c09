hierslam_add_layer(slam
  map_init.cpp
  config.cpp
  system.cpp
  checkpoint.cpp
  tracking/tracker_adam.cpp
  tracking/tracker_factory.cpp
  tracking/tracker_ceres.cpp
  tracking/tracker_align.cpp
  tracking/tracker_gn.cpp
  tracking/render_alignment.cpp
  tracking/se3_manifold.cpp
  tracking/frame_pyramid.cpp
  mapping/keyframes.cpp
  mapping/keyframe_store.cpp
  mapping/densify.cpp
  mapping/optimize_map.cpp
  mapping/window_visibility.cpp
  run_files/frame_log.cpp
  run.cpp)
target_link_libraries(hierslam_slam PUBLIC hierslam_core hierslam_raster hierslam_io hierslam_semantics hierslam_train
  PRIVATE hierslam_losses hierslam_eval hierslam_optim OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)
target_link_libraries(hierslam_slam PRIVATE Ceres::ceres)
