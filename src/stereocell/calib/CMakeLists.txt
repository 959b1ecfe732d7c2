stereocell_add_library(
  NAME stereocell_calib
  SRCS board.cc board_types.cc calib_report.cc coverage.cc image_pairs.cc pair_capture.cc
       stereo_calibration.cc
  PUBLIC_LINK_LIBS stereocell_io opencv_calib3d opencv_imgproc opencv_videoio
                   opencv_aruco)

stereocell_add_test(NAME calib/board_test SRCS board_test.cc
                    LINK_LIBS stereocell_calib)
stereocell_add_test(NAME calib/stereo_calibration_test
                    SRCS stereo_calibration_test.cc
                    LINK_LIBS stereocell_calib)
