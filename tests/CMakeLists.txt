add_library(stereocell_testing STATIC testing/testing.cc testing/cli_runner.cc
            testing/top_down_rig.cc)
target_include_directories(stereocell_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stereocell_testing PUBLIC GTest::gtest stereocell_io
                      opencv_calib3d opencv_imgcodecs opencv_imgproc)
# Where tests find the sources (for ../shared/data) and the built CLI.
target_compile_definitions(stereocell_testing PRIVATE
  STEREOCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  STEREOCELL_BINARY_DIR="${PROJECT_BINARY_DIR}")
stereocell_set_warnings(stereocell_testing)

add_subdirectory(e2e)
add_subdirectory(fuzz)
