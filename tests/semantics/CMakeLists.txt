# Tests of the semantics layer: the shipped trees, the loader's rejections, the coding, the
# losses against central finite differences, F and its Adam, prediction and per-level mIoU
# (with the eval layer's frame_miou, as the caller computes it).
hierslam_add_test(test_semantics semantics
  test_class_tree.cpp
  test_tree_file.cpp
  test_semantic_losses.cpp
  test_linear_head.cpp
  test_prediction.cpp)
target_link_libraries(test_semantics PRIVATE hierslam_eval nlohmann_json::nlohmann_json)
