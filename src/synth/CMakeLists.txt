hierslam_add_layer(synth
  primitives.cpp texture.cpp object_models.cpp scene.cpp bvh.cpp trajectory.cpp raycaster.cpp
  synth_scene.cpp writer.cpp)
target_link_libraries(hierslam_synth PUBLIC hierslam_core hierslam_io
  PRIVATE OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_include_directories(hierslam_synth SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
