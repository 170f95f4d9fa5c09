hierslam_add_layer(losses
  pixel_weights.cpp
  gaussian_window.cpp
  l1_loss.cpp
  ssim_loss.cpp
  composite_losses.cpp)
target_link_libraries(hierslam_losses PUBLIC hierslam_core PRIVATE OpenMP::OpenMP_CXX)
