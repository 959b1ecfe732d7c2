add_executable(stereocell
  main.cc
  cli_common.cc
  cmd_bench.cc
  cmd_calibrate.cc
  cmd_capture.cc
  cmd_tune.cc
  cmd_clean.cc
  cmd_cubes.cc
  cmd_run.cc
  cmd_serve.cc
  viewer_api.cc
  viewer_server.cc
  cmd_cloud.cc
  cmd_demo.cc
  cmd_eval_folder.cc
  cmd_flags.cc
  cmd_live.cc
  cmd_disparity.cc
  cmd_objects.cc
  cmd_rectify.cc
  cmd_scene.cc
  cmd_synth.cc
  cmd_table.cc
  stereo_input.cc)
target_include_directories(stereocell PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(stereocell PRIVATE stereocell_rectify stereocell_synth stereocell_stereo
                      stereocell_eval stereocell_cloud stereocell_objects stereocell_scene stereocell_cubes stereocell_pipeline CLI11::CLI11)
target_link_libraries(stereocell PRIVATE PkgConfig::HTTPLIB opencv_highgui)
target_compile_definitions(stereocell PRIVATE
  STEREOCELL_WEB_ROOT="${PROJECT_BINARY_DIR}/web")
stereocell_set_warnings(stereocell)
# CLI11 2.1 is header-only and defines its validators as objects in every
# file that includes it: 7 s of compile a file in Release, 13 s under ASan,
# for each of the 18 command files. Built as two unity files, it is compiled
# twice (the Release build of this target went from about 510 s of CPU to
# about 130).
set_target_properties(stereocell PROPERTIES UNITY_BUILD ON
                      UNITY_BUILD_BATCH_SIZE 10)

# The viewer's page and the three.js files it loads, vendored from
# web/node_modules (installed by `make deps`) into build/web: it works
# offline, with no CDN.
set(web_src ${PROJECT_SOURCE_DIR}/web)
set(three ${web_src}/node_modules/three)
set(web_files
  ${web_src}/index.html ${web_src}/app.js ${web_src}/style.css)
set(vendor_files
  ${three}/build/three.module.js ${three}/build/three.core.js
  ${three}/examples/jsm/controls/OrbitControls.js
  ${three}/examples/jsm/loaders/PLYLoader.js)
set(web_out ${PROJECT_BINARY_DIR}/web)
set(web_outputs)
foreach(f ${web_files})
  get_filename_component(name ${f} NAME)
  list(APPEND web_outputs ${web_out}/${name})
  add_custom_command(OUTPUT ${web_out}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${f} ${web_out}/${name}
    DEPENDS ${f})
endforeach()
foreach(f ${vendor_files})
  get_filename_component(name ${f} NAME)
  list(APPEND web_outputs ${web_out}/vendor/${name})
  add_custom_command(OUTPUT ${web_out}/vendor/${name}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${web_out}/vendor
    COMMAND ${CMAKE_COMMAND} -E copy ${f} ${web_out}/vendor/${name}
    DEPENDS ${f})
endforeach()
add_custom_target(stereocell_web ALL DEPENDS ${web_outputs})
add_dependencies(stereocell stereocell_web)
# The CLI lives at build/stereocell.
set_target_properties(stereocell PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
