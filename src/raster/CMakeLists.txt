hierslam_add_layer(raster cpu/cpu_rasterizer.cpp)
target_link_libraries(hierslam_raster PUBLIC hierslam_core PRIVATE OpenMP::OpenMP_CXX)
