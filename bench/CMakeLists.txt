# Google Benchmark binaries; run by `make bench`, never by ctest.
function(stereocell_add_bench name)
  add_executable(${name} ${ARGN} keep_freed_memory.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE stereocell_rectify stereocell_stereo
                        benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE
    STEREOCELL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  stereocell_set_warnings(${name})
  set_target_properties(${name} PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endfunction()

stereocell_add_bench(calib_bench calib/calib_bench.cc bench_data.cc)
stereocell_add_bench(rectify_bench rectify/rectify_bench.cc bench_data.cc)
stereocell_add_bench(select_bench core/select_bench.cc)
stereocell_add_bench(sgm_bench stereo/sgm_bench.cc)
stereocell_add_bench(cloud_bench cloud/cloud_bench.cc)
target_link_libraries(cloud_bench PRIVATE stereocell_cloud stereocell_synth
                      Open3D::Open3D)
stereocell_add_bench(chain_bench pipeline/chain_bench.cc)
target_link_libraries(chain_bench PRIVATE stereocell_pipeline stereocell_synth)
stereocell_add_bench(real_tables_bench pipeline/real_tables_bench.cc
                     bench_data.cc)
target_link_libraries(real_tables_bench PRIVATE stereocell_pipeline)
