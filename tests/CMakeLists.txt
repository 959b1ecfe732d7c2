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

# make deps gives a fresh Debian 12 every program the tests call, and the
# pinned npm packages run on its Node.js 18 (scripts/check_deps.py). The two
# faults it exists for must make it fail: xauth left out of deps.sh, and a
# lock whose playwright-core needs Node.js 20.
set(check_deps /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/check_deps.py)
add_test(NAME deps/CheckDeps.MakeDepsInstallsWhatTheTestsCall
         COMMAND ${check_deps})
add_test(NAME deps/CheckDeps.FailsWhenXauthIsLeftOut
         COMMAND ${check_deps} --without xauth)
set_tests_properties(deps/CheckDeps.FailsWhenXauthIsLeftOut PROPERTIES
  PASS_REGULAR_EXPRESSION "missing: xauth .*scripts/deps.sh does not install")
add_test(NAME deps/CheckDeps.FailsWhenAnNpmPackageNeedsNode20
         COMMAND ${check_deps} --lock
                 ${CMAKE_CURRENT_SOURCE_DIR}/deps/node20-package-lock.json)
set_tests_properties(deps/CheckDeps.FailsWhenAnNpmPackageNeedsNode20
  PROPERTIES PASS_REGULAR_EXPRESSION
  "missing: .*playwright-core needs node >=20; Debian 12 ships Node.js 18")
set_tests_properties(deps/CheckDeps.MakeDepsInstallsWhatTheTestsCall
  deps/CheckDeps.FailsWhenXauthIsLeftOut
  deps/CheckDeps.FailsWhenAnNpmPackageNeedsNode20 PROPERTIES LABELS deps)

# Every command line of the README and the guides runs as written, on
# ../shared/data (skipped without it). The Release build only: under the
# sanitizers the same commands take several minutes and test nothing new.
if(STEREOCELL_PYTHON_MODULE)
  add_test(NAME docs/CommandsInTheDocsRunAsWritten
           COMMAND /usr/bin/python3
                   ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_doc_commands.py
                   --source ${PROJECT_SOURCE_DIR} --build ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR}/README.md
                   ${PROJECT_SOURCE_DIR}/docs/PYTHON.md
                   ${PROJECT_SOURCE_DIR}/docs/REAL_TABLES.md
                   ${PROJECT_SOURCE_DIR}/docs/CLI.md)
  set_tests_properties(docs/CommandsInTheDocsRunAsWritten PROPERTIES
                       SKIP_RETURN_CODE 77 LABELS docs TIMEOUT 900)
endif()
