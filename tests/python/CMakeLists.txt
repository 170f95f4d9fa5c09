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

# The bindings' pytest suite (python/bindings/tests) against the extension built in this tree
# (target hierslam_python: <build>/python/hierslam), run by the interpreter it was built for.
# Includes one test that pip-installs ./python into a fresh venv (a few minutes the first time;
# its scikit-build-core build folder is kept in <build>/pip-build so later runs relink only);
# HIERSLAM_SKIP_INSTALL_TEST=1 in the environment skips it.
get_property(HIERSLAM_PYTHON_EXECUTABLE GLOBAL PROPERTY HIERSLAM_PYTHON_EXECUTABLE)
get_property(HIERSLAM_PYTHON_MODULE_DIR GLOBAL PROPERTY HIERSLAM_PYTHON_MODULE_DIR)
if(TARGET hierslam_python)
  add_test(NAME python.bindings
           COMMAND ${HIERSLAM_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${HIERSLAM_PY_DIR}/bindings/tests
           WORKING_DIRECTORY ${HIERSLAM_PY_DIR})
  set_tests_properties(python.bindings PROPERTIES
    ENVIRONMENT "PYTHONPATH=${HIERSLAM_PYTHON_MODULE_DIR};PYTHONDONTWRITEBYTECODE=1;HIERSLAM_PIP_BUILD_DIR=${CMAKE_BINARY_DIR}/pip-build"
    TIMEOUT 1500)
else()
  message(STATUS "hierslam_python not built: python.bindings test not added")
endif()

# The viewer's suite (python/viz_tests, hierslam.viz) through scripts/viewer_tests.sh, which
# makes <build>/viewer-venv with rerun-sdk once (pip; skipped when offline) and runs pytest
# there against this build's extension and hierslam_run. The web-viewer test needs Chromium
# (scripts/run_tests.sh installs Debian's when it can) and skips without it.
if(TARGET hierslam_python)
  add_test(NAME python.viewer
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/viewer_tests.sh ${HIERSLAM_PYTHON_EXECUTABLE}
                   ${HIERSLAM_PYTHON_MODULE_DIR} ${CMAKE_BINARY_DIR}/viewer-venv
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.viewer PROPERTIES
    ENVIRONMENT "HIERSLAM_RUN=${CMAKE_BINARY_DIR}/bin/hierslam_run"
    SKIP_RETURN_CODE 77
    TIMEOUT 900)
endif()

# hierslam-suite (python/suite_tests): suites of tiny generated runs through the local pool, with
# this build's hierslam_run and hierslam_synth; pure Python from python/src, no extension.
# The Ray engine's test (and the plots) run in python.suite_ray, through scripts/suite_tests.sh,
# which makes <build>/suite-venv with ray and matplotlib once (pip; skipped when offline).
if(Python3_Interpreter_FOUND AND TARGET hierslam_run AND TARGET hierslam_synth_cli)
  add_test(NAME python.suite
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${HIERSLAM_PY_DIR}/suite_tests
           WORKING_DIRECTORY ${HIERSLAM_PY_DIR})
  set_tests_properties(python.suite PROPERTIES
    ENVIRONMENT "PYTHONPATH=${HIERSLAM_PY_DIR}/src;PYTHONDONTWRITEBYTECODE=1;HIERSLAM_RUN=${CMAKE_BINARY_DIR}/bin/hierslam_run"
    TIMEOUT 600)
  add_test(NAME python.suite_ray
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/suite_tests.sh ${Python3_EXECUTABLE} ${CMAKE_BINARY_DIR}/suite-venv
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.suite_ray PROPERTIES
    ENVIRONMENT "HIERSLAM_RUN=${CMAKE_BINARY_DIR}/bin/hierslam_run"
    SKIP_RETURN_CODE 77
    TIMEOUT 900)
endif()
