# The Python tree builder's pytest suite (python/tests), run from the source tree:
# the package is imported from python/src via PYTHONPATH, nothing is installed.
# Needs pytest; the WordNet tests need Debian's wordnet-base (they skip without it).
find_package(Python3 COMPONENTS Interpreter)
get_filename_component(HIERSLAM_PY_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../python" ABSOLUTE)
if(Python3_Interpreter_FOUND)
  add_test(NAME python.tree_builder
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${HIERSLAM_PY_DIR}/tests
           WORKING_DIRECTORY ${HIERSLAM_PY_DIR})
  set_tests_properties(python.tree_builder PROPERTIES
    ENVIRONMENT "PYTHONPATH=${HIERSLAM_PY_DIR}/src;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 300)
else()
  message(STATUS "Python3 interpreter not found: python.tree_builder test not added")
endif()
