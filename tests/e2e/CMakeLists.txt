# Subprocess tests of the CLI: exit codes, error lines, artifacts.
stereocell_add_test(NAME e2e/cli_calibrate_test SRCS cli_calibrate_test.cc
                    LINK_LIBS stereocell_io opencv_imgproc)
stereocell_add_test(NAME e2e/cli_demo_test SRCS cli_demo_test.cc
                    LINK_LIBS stereocell_io)
stereocell_add_test(NAME e2e/cli_bench_test SRCS cli_bench_test.cc
                    LINK_LIBS stereocell_io)
stereocell_add_test(NAME e2e/cli_disparity_test SRCS cli_disparity_test.cc
                    LINK_LIBS stereocell_io opencv_imgproc)
stereocell_add_test(NAME e2e/cli_cloud_test SRCS cli_cloud_test.cc
                    LINK_LIBS stereocell_io opencv_imgproc)
stereocell_add_test(NAME e2e/cli_clean_test SRCS cli_clean_test.cc
                    LINK_LIBS stereocell_io)
stereocell_add_test(NAME e2e/cli_objects_test SRCS cli_objects_test.cc
                    LINK_LIBS stereocell_io opencv_imgproc opencv_imgcodecs)
stereocell_add_test(NAME e2e/cli_cubes_test SRCS cli_cubes_test.cc
                    LINK_LIBS stereocell_io stereocell_cubes Open3D::Open3D)
stereocell_add_test(NAME e2e/cli_run_test SRCS cli_run_test.cc
                    LINK_LIBS stereocell_io stereocell_cubes)
stereocell_add_test(NAME e2e/cli_serve_test SRCS cli_serve_test.cc
                    LINK_LIBS stereocell_io PkgConfig::HTTPLIB opencv_imgcodecs)
stereocell_add_test(NAME e2e/cli_capture_test SRCS cli_capture_test.cc
                    LINK_LIBS stereocell_io stereocell_stereo opencv_videoio
                              opencv_calib3d opencv_imgcodecs)
stereocell_add_test(NAME e2e/cli_bad_input_test SRCS cli_bad_input_test.cc
                    LINK_LIBS stereocell_io opencv_imgcodecs)
stereocell_add_test(NAME e2e/cli_flags_test SRCS cli_flags_test.cc)
stereocell_add_test(NAME e2e/cli_live_test SRCS cli_live_test.cc
                    LINK_LIBS opencv_videoio opencv_imgproc)
stereocell_add_test(NAME e2e/cli_live_viewer_test SRCS cli_live_viewer_test.cc
                    LINK_LIBS stereocell_io)
