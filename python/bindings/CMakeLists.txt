# The Python extension module hierslam._core: pybind11 bindings of the public API
# (include/hierslam/) and nothing behind it.
#
# Two ways in:
#  - the normal build tree (developers, ctest): target `hierslam_python`, built when pybind11
#    and the interpreter's headers are found. The module and a copy of python/src/hierslam/
#    land in <build>/python/hierslam/, so `PYTHONPATH=<build>/python python3 -c "import hierslam"`
#    works without installing anything (tests/python: the python.bindings test).
#  - `pip install ./python` (scikit-build-core, python/CMakeLists.txt): the same target,
#    installed into the wheel's hierslam/ package by python/CMakeLists.txt.
option(HIERSLAM_BUILD_PYTHON "Build the Python extension hierslam._core (needs pybind11 and Python headers)" ON)
if(NOT HIERSLAM_BUILD_PYTHON)
  return()
endif()

# Which interpreter: scikit-build-core names it (Python_EXECUTABLE); so may the developer
# (-DPython_EXECUTABLE=...). Otherwise take the first of `python3` on PATH and /usr/bin/python3
# that can import numpy and pytest (the bindings' tests need both; Debian's python3-numpy and
# python3-pytest serve /usr/bin/python3, not a pyenv interpreter ahead of it on PATH).
if(NOT SKBUILD AND NOT Python_EXECUTABLE)
  find_program(_hs_path_python3 NAMES python3 NO_CACHE)
  set(_hs_chosen "")
  foreach(_hs_candidate IN ITEMS ${_hs_path_python3} /usr/bin/python3)
    if(EXISTS "${_hs_candidate}" AND NOT _hs_chosen)
      execute_process(COMMAND "${_hs_candidate}" -c "import numpy, pytest"
                      RESULT_VARIABLE _hs_rc OUTPUT_QUIET ERROR_QUIET)
      if(_hs_rc EQUAL 0)
        set(_hs_chosen "${_hs_candidate}")
      endif()
    endif()
  endforeach()
  if(_hs_chosen)
    set(Python_EXECUTABLE "${_hs_chosen}" CACHE FILEPATH "Interpreter of the hierslam Python bindings")
  endif()
endif()

find_package(Python 3.8 COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "hierslam: Python bindings not built (need Python headers and pybind11: "
                 "apt-get install python3-dev pybind11-dev)")
  return()
endif()
message(STATUS "hierslam: Python bindings for ${Python_EXECUTABLE} (pybind11 ${pybind11_VERSION})")

pybind11_add_module(hierslam_python MODULE
  module.cpp
  render.cpp
  maps.cpp
  datasets.cpp
  slam.cpp)
set_target_properties(hierslam_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/hierslam)
# Public headers only: the include path is the one the layers export (include/), not src/.
target_link_libraries(hierslam_python PRIVATE hierslam OpenMP::OpenMP_CXX)
target_compile_options(hierslam_python PRIVATE -Wall -Wextra)

# The pure-Python part of the package beside the module, so <build>/python is importable.
file(GLOB _hs_py_files CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/python/src/hierslam/*.py
  ${PROJECT_SOURCE_DIR}/python/src/hierslam/*.pyi
  ${PROJECT_SOURCE_DIR}/python/src/hierslam/py.typed)
# The viewer subpackage (hierslam.viz; its Rerun dependency is an optional extra).
file(GLOB _hs_viz_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/src/hierslam/viz/*.py)
set(_hs_stamp ${CMAKE_CURRENT_BINARY_DIR}/python_files.stamp)
add_custom_command(OUTPUT ${_hs_stamp}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/python/hierslam/viz
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_hs_py_files} ${CMAKE_BINARY_DIR}/python/hierslam/
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_hs_viz_files} ${CMAKE_BINARY_DIR}/python/hierslam/viz/
  COMMAND ${CMAKE_COMMAND} -E touch ${_hs_stamp}
  DEPENDS ${_hs_py_files} ${_hs_viz_files}
  COMMENT "hierslam: Python package files into ${CMAKE_BINARY_DIR}/python/hierslam")
add_custom_target(hierslam_python_files DEPENDS ${_hs_stamp})
add_dependencies(hierslam_python hierslam_python_files)

# For tests/python (the python.bindings test).
set_property(GLOBAL PROPERTY HIERSLAM_PYTHON_EXECUTABLE "${Python_EXECUTABLE}")
set_property(GLOBAL PROPERTY HIERSLAM_PYTHON_MODULE_DIR "${CMAKE_BINARY_DIR}/python")
