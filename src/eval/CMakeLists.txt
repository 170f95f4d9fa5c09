hierslam_add_layer(eval
  trajectory_error.cpp
  eval_schedule.cpp
  image_metrics.cpp
  ssim_metrics.cpp
  semantic_metrics.cpp)
target_link_libraries(hierslam_eval PUBLIC hierslam_core PRIVATE OpenMP::OpenMP_CXX)
