hierslam_add_layer(raster
  cpu/project.cpp
  cpu/bin.cpp
  cpu/radix_sort.cpp
  cpu/blend_forward.cpp
  cpu/blend_backward.cpp
  cpu/project_backward.cpp
  cpu/pipeline.cpp
  cpu/cpu_rasterizer.cpp)
target_link_libraries(hierslam_raster PUBLIC hierslam_core PRIVATE OpenMP::OpenMP_CXX)
