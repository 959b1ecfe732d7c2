stereocell_add_library(
  NAME stereocell_cloud
  SRCS clean.cc neighbour_grid.cc outlier_filters.cc plane_fit.cc point_cloud.cc
       voxel_grid.cc
  PUBLIC_LINK_LIBS stereocell_io opencv_imgproc
  PRIVATE_LINK_LIBS Open3D::Open3D)

stereocell_add_test(NAME cloud/point_cloud_test SRCS point_cloud_test.cc
                    LINK_LIBS stereocell_cloud stereocell_synth
                              stereocell_rectify)
stereocell_add_test(NAME cloud/plane_fit_test SRCS plane_fit_test.cc
                    LINK_LIBS stereocell_cloud stereocell_stereo stereocell_synth
                              stereocell_rectify)
stereocell_add_test(NAME cloud/clean_test SRCS clean_test.cc
                    LINK_LIBS stereocell_cloud Open3D::Open3D)
stereocell_add_test(NAME cloud/voxel_grid_test SRCS voxel_grid_test.cc
                    LINK_LIBS stereocell_cloud Open3D::Open3D)
stereocell_add_test(NAME cloud/outlier_filters_test SRCS outlier_filters_test.cc
                    LINK_LIBS stereocell_cloud stereocell_stereo Open3D::Open3D)
