hierslam_add_layer(optim adam.cpp)
target_link_libraries(hierslam_optim PUBLIC hierslam_core PRIVATE OpenMP::OpenMP_CXX)
