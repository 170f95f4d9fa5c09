hierslam_add_layer(semantics
  tree_file.cpp
  class_tree.cpp
  encoding.cpp
  linear_head.cpp
  semantic_losses.cpp
  prediction.cpp
  palette.cpp)
target_link_libraries(hierslam_semantics PUBLIC hierslam_core
  PRIVATE hierslam_optim nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
