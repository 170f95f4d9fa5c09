# Thin command-line front ends: parse arguments, call the library, print.
function(hierslam_add_app name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE hierslam)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
endfunction()

# The executable is called hierslam_synth, like the library target, hence the _cli target name.
hierslam_add_app(hierslam_synth_cli hierslam_synth.cpp)
set_target_properties(hierslam_synth_cli PROPERTIES OUTPUT_NAME hierslam_synth)
target_link_libraries(hierslam_synth_cli PRIVATE hierslam_synth)

hierslam_add_app(hierslam_bench hierslam_bench.cpp bench/semantics_bench.cpp bench/loops_bench.cpp bench/soak_bench.cpp)
target_link_libraries(hierslam_bench PRIVATE nlohmann_json::nlohmann_json)
target_include_directories(hierslam_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
hierslam_add_app(hierslam_render hierslam_render.cpp)
hierslam_add_app(hierslam_run hierslam_run.cpp)
target_link_libraries(hierslam_run PRIVATE nlohmann_json::nlohmann_json)
