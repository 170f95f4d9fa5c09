hierslam_add_layer(io
  class_list.cpp
  image_writing.cpp
  line_plot.cpp
  text_files.cpp
  image_files.cpp
  pose_files.cpp
  intrinsics_files.cpp
  trajectory_files.cpp
  dataset_common.cpp
  frame_building.cpp
  file_dataset.cpp
  replica.cpp
  scannet.cpp
  tum.cpp
  icl.cpp
  open_dataset.cpp
  map_ply.cpp)
target_link_libraries(hierslam_io PUBLIC hierslam_core
  PRIVATE nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(hierslam_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
