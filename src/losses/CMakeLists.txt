hierslam_add_layer(losses
  pixel_weights.cpp
  gaussian_window.cpp
  l1_loss.cpp
  ssim_loss.cpp
  composite_losses.cpp)
target_link_libraries(hierslam_losses PUBLIC hierslam_core PRIVATE OpenMP::OpenMP_CXX)
# The SSIM window's weighted sums are compiled per instruction set (target attributes); without
# contraction into fused multiply-adds every variant computes the same bits.
set_source_files_properties(gaussian_window.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
