add_executable(stereocell
  main.cc
  cli_common.cc
  cmd_bench.cc
  cmd_calibrate.cc
  cmd_clean.cc
  cmd_cubes.cc
  cmd_run.cc
  cmd_cloud.cc
  cmd_demo.cc
  cmd_disparity.cc
  cmd_objects.cc
  cmd_rectify.cc
  cmd_scene.cc
  cmd_synth.cc
  stereo_input.cc)
target_include_directories(stereocell PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(stereocell PRIVATE stereocell_rectify stereocell_synth stereocell_stereo
                      stereocell_eval stereocell_cloud stereocell_objects stereocell_scene stereocell_cubes stereocell_pipeline CLI11::CLI11)
stereocell_set_warnings(stereocell)
# The CLI lives at build/stereocell.
set_target_properties(stereocell PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
