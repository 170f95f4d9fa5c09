hierslam_add_layer(io class_list.cpp)
target_link_libraries(hierslam_io PUBLIC hierslam_core
  PRIVATE nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(hierslam_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
