hierslam_add_layer(slam map_init.cpp)
target_link_libraries(hierslam_slam PUBLIC hierslam_core hierslam_raster hierslam_io
  PRIVATE OpenMP::OpenMP_CXX)
