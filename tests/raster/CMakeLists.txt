hierslam_add_test(test_raster raster test_forward.cpp test_gradients.cpp test_sort.cpp test_pose_jacobian.cpp)
