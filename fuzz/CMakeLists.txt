# libFuzzer targets (clang only): `make fuzz` builds them in build-fuzz/
# with ASan and UBSan and runs each for a bounded time (scripts/fuzz.sh).
add_library(stereocell_fuzz_inputs STATIC fuzz_inputs.cc
            ${PROJECT_SOURCE_DIR}/apps/stereocell/viewer_api.cc)
target_include_directories(stereocell_fuzz_inputs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stereocell_fuzz_inputs PUBLIC stereocell_io
                      stereocell_stereo stereocell_cubes)
set(targets point_cloud pfm calib_txt rig_yaml json_config http_request)
set(all)
foreach(t ${targets})
  add_executable(fuzz_${t} fuzz_${t}.cc)
  target_link_libraries(fuzz_${t} PRIVATE stereocell_fuzz_inputs)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  list(APPEND all fuzz_${t})
endforeach()
add_custom_target(fuzz_all DEPENDS ${all})
