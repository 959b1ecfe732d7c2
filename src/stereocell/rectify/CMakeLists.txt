stereocell_add_library(
  NAME stereocell_rectify
  SRCS epipolar_check.cc preview.cc rectification.cc
  PUBLIC_LINK_LIBS stereocell_calib opencv_calib3d opencv_imgproc
                   opencv_features2d)

stereocell_add_test(NAME rectify/rectification_test
                    SRCS rectification_test.cc
                    LINK_LIBS stereocell_rectify)
