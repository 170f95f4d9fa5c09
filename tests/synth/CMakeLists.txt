# Tests of the synth layer.
hierslam_add_test(test_synth synth
  test_scene.cpp test_trajectory.cpp test_render.cpp test_writer.cpp)
# The tests read the written PNGs and JSON back, and run the command-line tool.
target_link_libraries(test_synth PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_include_directories(test_synth SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(test_synth hierslam_synth_cli)
target_compile_definitions(test_synth PRIVATE HIERSLAM_SYNTH_APP="$<TARGET_FILE:hierslam_synth_cli>")
