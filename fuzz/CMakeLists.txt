# libFuzzer harnesses, one per reader (HIERSLAM_FUZZ=ON, clang; scripts/fuzz.sh builds and runs
# them). The top-level CMakeLists.txt compiles everything with ASan, UBSan and
# -fsanitize=fuzzer-no-link; the harnesses add libFuzzer's main(). Each reads fuzz/corpus/<name>/.
# hierslam_add_fuzzer(NAME LAYER): fuzz_NAME.cpp, linked to the layer that holds the reader.
function(hierslam_add_fuzzer name layer)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE hierslam_${layer} ${OpenCV_LIBS})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_include_directories(fuzz_${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_options(fuzz_${name} PRIVATE -Wall -Wextra)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endfunction()

hierslam_add_fuzzer(map_ply io)
hierslam_add_fuzzer(checkpoint slam)
hierslam_add_fuzzer(class_tree semantics)
hierslam_add_fuzzer(slam_config slam)
hierslam_add_fuzzer(tum_trajectory io)
hierslam_add_fuzzer(pose_files io)
hierslam_add_fuzzer(intrinsics io)
hierslam_add_fuzzer(image_files io)

# Writes the seed corpora (fuzz/corpus/ holds its output, committed).
add_executable(make_fuzz_seeds make_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE hierslam_slam ${OpenCV_LIBS})
target_include_directories(make_fuzz_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(make_fuzz_seeds SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
