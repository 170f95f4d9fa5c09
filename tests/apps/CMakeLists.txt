# The command-line programs as a user runs them (they must be built: the tests run build/bin/*).
hierslam_add_test(test_apps slam test_hierslam_run.cpp)
target_link_libraries(test_apps PRIVATE hierslam_synth nlohmann_json::nlohmann_json)
add_dependencies(test_apps hierslam_run)
