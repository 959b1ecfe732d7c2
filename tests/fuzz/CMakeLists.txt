# The fuzz targets' inputs replayed by the normal build (see fuzz/).
add_library(stereocell_fuzz_replay STATIC
            ${PROJECT_SOURCE_DIR}/fuzz/fuzz_inputs.cc
            ${PROJECT_SOURCE_DIR}/apps/stereocell/viewer_api.cc)
target_include_directories(stereocell_fuzz_replay PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stereocell_fuzz_replay PUBLIC stereocell_io
                      stereocell_stereo stereocell_cubes)
stereocell_add_test(NAME fuzz/replay_test SRCS replay_test.cc
                    LINK_LIBS stereocell_fuzz_replay)
