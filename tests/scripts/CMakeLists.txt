# scripts/get_dataset.sh on archives the test makes (no network): pytest, and hierslam_render
# from this build opens what it unpacks.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME scripts.get_dataset
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/test_get_dataset.py
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(scripts.get_dataset PROPERTIES
    ENVIRONMENT "HIERSLAM_BIN_DIR=${CMAKE_BINARY_DIR}/bin;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 300)
else()
  message(STATUS "Python3 interpreter not found: scripts.get_dataset test not added")
endif()
