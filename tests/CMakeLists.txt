find_package(GTest REQUIRED)
include(GoogleTest)

# Each test executable links only the layer it tests: hierslam_add_test(NAME LAYER sources...).
# Where the real sample data lives; HIERSLAM_SHARED_DATA overrides it at run time and tests
# that need it skip when neither exists.
set(HIERSLAM_SHARED_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data")

function(hierslam_add_test name layer)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE hierslam_${layer} GTest::gtest_main OpenMP::OpenMP_CXX)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  # The Vulkan tests include the backend's private headers, which use GLM (push_constants.h).
  if(name MATCHES "vulkan" AND HIERSLAM_WITH_VULKAN)
    target_link_libraries(${name} PRIVATE glm::glm)
  endif()
  target_compile_definitions(${name} PRIVATE
    HIERSLAM_SHARED_DATA_DEFAULT="${HIERSLAM_SHARED_DATA_DEFAULT}"
    HIERSLAM_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
    HIERSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The Vulkan backend's executables (test_*vulkan*) get "<layer>.vulkan." so that
  # `ctest -R vulkan` selects them all.
  set(prefix "${layer}.")
  if(name MATCHES "vulkan")
    set(prefix "${layer}.vulkan.")
  endif()
  gtest_discover_tests(${name} TEST_PREFIX "${prefix}" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

add_subdirectory(core)
add_subdirectory(raster)
add_subdirectory(io)
add_subdirectory(losses)
add_subdirectory(eval)
add_subdirectory(synth)
add_subdirectory(python)
add_subdirectory(scripts)
add_subdirectory(semantics)
add_subdirectory(train)
add_subdirectory(slam)
add_subdirectory(apps)
