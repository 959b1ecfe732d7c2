# Subprocess tests of the CLI: exit codes, error lines, artifacts.
stereocell_add_test(NAME e2e/cli_calibrate_test SRCS cli_calibrate_test.cc
                    LINK_LIBS stereocell_io opencv_imgproc)
