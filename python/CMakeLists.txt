# The CMake project of `pip install ./python` (scikit-build-core, pyproject.toml): builds the
# hierslam layers from the repository root (no tests, no apps) and installs the extension
# hierslam._core into the wheel's hierslam/ package; pyproject.toml adds the pure-Python
# packages (src/hierslam, src/hierslam_tree).
cmake_minimum_required(VERSION 3.25)
project(hierslam_python_package LANGUAGES CXX)

if(NOT SKBUILD)
  message(WARNING "python/CMakeLists.txt is meant for `pip install ./python`; developers "
                  "build the target hierslam_python of the top-level project instead.")
endif()

set(HIERSLAM_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(HIERSLAM_BUILD_PYTHON ON CACHE BOOL "" FORCE)
# Only what the extension links is built (the apps are left out).
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. hierslam EXCLUDE_FROM_ALL)
if(NOT TARGET hierslam_python)
  message(FATAL_ERROR "hierslam: the Python extension cannot be built here (pybind11 or the "
                      "Python headers were not found: apt-get install python3-dev pybind11-dev)")
endif()
set_target_properties(hierslam_python PROPERTIES EXCLUDE_FROM_ALL OFF)
# (Install rules of an EXCLUDE_FROM_ALL directory do not run, hence the rule here.)
install(TARGETS hierslam_python LIBRARY DESTINATION hierslam)
