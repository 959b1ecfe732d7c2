stereocell_add_library(
  NAME stereocell_cloud
  SRCS point_cloud.cc
  PUBLIC_LINK_LIBS stereocell_io opencv_imgproc)

stereocell_add_test(NAME cloud/point_cloud_test SRCS point_cloud_test.cc
                    LINK_LIBS stereocell_cloud stereocell_synth
                              stereocell_rectify)
