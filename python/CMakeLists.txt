# The Python module `stereocell` (pybind11, Debian's pybind11-dev), built
# into build/python/ with its type stubs: PYTHONPATH=build/python python3.
# For Debian's own interpreter (the one with Debian's numpy and cv2, and
# the one the tests run), not a python3 first on PATH.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(stereocell_python MODULE NO_EXTRAS
  stereocell_module.cc
  ${PROJECT_SOURCE_DIR}/apps/stereocell/stereo_input.cc)
set_target_properties(stereocell_python PROPERTIES
  OUTPUT_NAME stereocell
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_include_directories(stereocell_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(stereocell_python PRIVATE stereocell_pipeline
  stereocell_objects stereocell_cloud stereocell_calib stereocell_rectify
  stereocell_stereo stereocell_io CLI11::CLI11)
stereocell_set_warnings(stereocell_python)
add_custom_command(TARGET stereocell_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy
          ${CMAKE_CURRENT_SOURCE_DIR}/stereocell.pyi
          ${PROJECT_BINARY_DIR}/python/stereocell.pyi)

if(STEREOCELL_BUILD_TESTS)
  # Debian's own interpreter (not the one that built it, nor a python3
  # first on PATH), with Debian's pytest, numpy and cv2.
  add_test(NAME python/pytest
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python/pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;STEREOCELL_CLI=${PROJECT_BINARY_DIR}/stereocell;STEREOCELL_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    LABELS python)
endif()
