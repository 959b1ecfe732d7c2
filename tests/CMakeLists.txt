add_library(stereocell_testing STATIC testing/testing.cc testing/cli_runner.cc)
target_include_directories(stereocell_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stereocell_testing PUBLIC GTest::gtest)
stereocell_set_warnings(stereocell_testing)

add_subdirectory(e2e)
