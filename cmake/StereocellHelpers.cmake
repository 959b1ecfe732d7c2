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
  add_test(NAME ${ARG_NAME} COMMAND ${exe})
  # A GTEST_SKIP'd test prints "[  SKIPPED ]"; CTest then reports it as
  # skipped (never as passed).
  set_tests_properties(${ARG_NAME} PROPERTIES
    SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
    ENVIRONMENT "STEREOCELL_SOURCE_DIR=${PROJECT_SOURCE_DIR};STEREOCELL_BINARY_DIR=${PROJECT_BINARY_DIR}")
  if(ARG_LABELS)
    set_tests_properties(${ARG_NAME} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
endfunction()
