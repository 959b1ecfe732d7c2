cmake_minimum_required(VERSION 3.22)
project(stereocell VERSION 0.1.0 LANGUAGES CXX)

include(CMakeDependentOption)
cmake_dependent_option(STEREOCELL_BUILD_TESTS "Build the tests" ON
                       "CMAKE_PROJECT_NAME STREQUAL PROJECT_NAME" OFF)
option(STEREOCELL_BUILD_BENCH "Build the benchmarks" ON)
option(STEREOCELL_WERROR "Treat warnings as errors" OFF)
option(STEREOCELL_ENABLE_ASAN "Build with AddressSanitizer + UBSan" OFF)
option(STEREOCELL_FUZZ "Build the libFuzzer targets (clang)" OFF)
option(STEREOCELL_BUILD_PYTHON "Build the Python module (build/python)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# ccache (Debian's, installed by make deps) when it is there: its cache lives
# outside the checkout (~/.cache/ccache), so builds of other clones on the
# same machine share it; the paths are taken relative to the source folder
# so that a clone at another path hits too. Without ccache the build is the
# same, only slower. -DSTEREOCELL_CCACHE=OFF turns it off.
option(STEREOCELL_CCACHE "Compile through ccache when it is installed" ON)
find_program(STEREOCELL_CCACHE_PROGRAM ccache)
if(STEREOCELL_CCACHE AND STEREOCELL_CCACHE_PROGRAM
   AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env
      CCACHE_BASEDIR=${PROJECT_SOURCE_DIR} CCACHE_NOHASHDIR=1
      CCACHE_SLOPPINESS=pch_defines,time_macros ${STEREOCELL_CCACHE_PROGRAM})
endif()
if(STEREOCELL_ENABLE_ASAN)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(STEREOCELL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio highgui
             features2d ximgproc)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(Open3D REQUIRED)
# cpp-httplib (the viewer's server) has no CMake config on Debian 12.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
if(STEREOCELL_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
endif()
if(STEREOCELL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

include(cmake/StereocellHelpers.cmake)

# The Python module: not in a sanitizer or fuzz build (an ASan extension
# needs the interpreter itself started with the runtime preloaded).
if(STEREOCELL_BUILD_PYTHON AND NOT STEREOCELL_FUZZ
   AND NOT STEREOCELL_ENABLE_ASAN)
  set(STEREOCELL_PYTHON_MODULE ON)
  # The libraries go into a shared module too: position-independent code.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
else()
  set(STEREOCELL_PYTHON_MODULE OFF)
endif()
add_subdirectory(src/stereocell)
if(STEREOCELL_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
add_subdirectory(apps/stereocell)
if(STEREOCELL_PYTHON_MODULE)
  add_subdirectory(python)
endif()
if(STEREOCELL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(STEREOCELL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
