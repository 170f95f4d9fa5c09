cmake_minimum_required(VERSION 3.25)
project(hierslam VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every executable (apps and tests) lands in <build>/bin/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(HIERSLAM_BUILD_TESTS "Build the GoogleTest suite" ON)

# Sanitizer and fuzzing builds (clang; scripts/run_sanitizers.sh and scripts/fuzz.sh use them).
# HIERSLAM_SANITIZE: everything (libraries, apps, tests) with AddressSanitizer and
# UndefinedBehaviorSanitizer; undefined behaviour aborts instead of printing and going on,
# so a test that hits it fails.
# HIERSLAM_FUZZ: the same instrumentation plus libFuzzer's coverage, and the harnesses of fuzz/.
option(HIERSLAM_SANITIZE "Build with -fsanitize=address,undefined (clang)" OFF)
option(HIERSLAM_FUZZ "Build the libFuzzer harnesses of fuzz/ (clang; implies the sanitizers)" OFF)
if(HIERSLAM_SANITIZE OR HIERSLAM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HIERSLAM_SANITIZE and HIERSLAM_FUZZ need clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  set(_hierslam_sanitizers address,undefined)
  add_compile_options(-fsanitize=${_hierslam_sanitizers} -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${_hierslam_sanitizers})
  if(HIERSLAM_FUZZ)
    # Coverage for libFuzzer in every object; only the harnesses link libFuzzer's main().
    add_compile_options(-fsanitize=fuzzer-no-link)
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Ceres REQUIRED)

# The Vulkan backend needs the Vulkan headers, glslangValidator and GLM (the host's mirror of
# the shaders' types, src/raster/vulkan/push_constants.h) at build time; the loader itself is
# opened at run time, so a build with the backend still runs where Vulkan is absent.
find_package(Vulkan QUIET)
find_package(glm QUIET)
find_program(HIERSLAM_GLSLANG glslangValidator)
if(Vulkan_FOUND AND HIERSLAM_GLSLANG AND glm_FOUND)
  set(_hierslam_vulkan_default ON)
else()
  set(_hierslam_vulkan_default OFF)
  message(STATUS "Vulkan backend off: needs the Vulkan headers (libvulkan-dev), glslangValidator (glslang-tools) and GLM (libglm-dev)")
endif()
option(HIERSLAM_WITH_VULKAN "Build the Vulkan compute backend" ${_hierslam_vulkan_default})
if(HIERSLAM_WITH_VULKAN AND NOT (Vulkan_FOUND AND HIERSLAM_GLSLANG AND glm_FOUND))
  message(FATAL_ERROR "HIERSLAM_WITH_VULKAN is ON but the Vulkan headers, glslangValidator or GLM are missing")
endif()

add_subdirectory(src)
add_subdirectory(apps)
add_subdirectory(python/bindings)  # hierslam._core, when pybind11 is found (HIERSLAM_BUILD_PYTHON)

if(HIERSLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(HIERSLAM_FUZZ)
  add_subdirectory(fuzz)
endif()
