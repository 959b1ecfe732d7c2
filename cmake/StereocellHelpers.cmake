# Helpers that keep every module's CMakeLists short and uniform.
#
# stereocell_add_library(NAME stereocell_<mod> SRCS ... PUBLIC_LINK_LIBS ...
#                        PRIVATE_LINK_LIBS ...)
#   One static library per module; a module names only the targets below it,
#   so an include that points upwards fails to link.
# stereocell_add_test(NAME <mod>/<test> SRCS ... LINK_LIBS ... [LABELS ...])
#   One GoogleTest executable registered with CTest under NAME.

function(stereocell_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(STEREOCELL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

function(stereocell_add_library)
  cmake_parse_arguments(ARG "" "NAME" "SRCS;PUBLIC_LINK_LIBS;PRIVATE_LINK_LIBS"
                        ${ARGN})
  add_library(${ARG_NAME} STATIC ${ARG_SRCS})
  string(REPLACE "stereocell_" "" short ${ARG_NAME})
  add_library(stereocell::${short} ALIAS ${ARG_NAME})
  target_include_directories(${ARG_NAME} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
  target_link_libraries(${ARG_NAME}
    PUBLIC ${ARG_PUBLIC_LINK_LIBS}
    PRIVATE ${ARG_PRIVATE_LINK_LIBS})
  stereocell_set_warnings(${ARG_NAME})
endfunction()

function(stereocell_add_test)
  if(NOT STEREOCELL_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME" "SRCS;LINK_LIBS;LABELS" ${ARGN})
  string(REPLACE "/" "_" exe ${ARG_NAME})
  add_executable(${exe} ${ARG_SRCS})
  target_link_libraries(${exe} PRIVATE ${ARG_LINK_LIBS} stereocell_testing
                        GTest::gtest GTest::gtest_main)
  stereocell_set_warnings(${exe})
  # One CTest test per GoogleTest case, named "<module>/<Suite>.<Case>", so
  # `ctest -R calib/` works and a case that calls GTEST_SKIP (real data
  # missing) is reported as skipped while its neighbours still count as
  # passed.
  get_filename_component(module ${ARG_NAME} DIRECTORY)
  gtest_discover_tests(${exe}
    TEST_PREFIX "${module}/"
    DISCOVERY_MODE PRE_TEST
    PROPERTIES
      SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
      LABELS "${module};${ARG_LABELS}")
endfunction()
