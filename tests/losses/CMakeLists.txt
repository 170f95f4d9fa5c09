# Tests of the losses layer: values by hand and against a direct SSIM, gradients against
# central finite differences.
hierslam_add_test(test_losses losses
  test_l1.cpp
  test_ssim.cpp
  test_gaussian_window.cpp
  test_color_depth.cpp)
