stereocell_add_library(
  NAME stereocell_pipeline
  SRCS artifacts.cc chain.cc live_cell.cc
  PUBLIC_LINK_LIBS stereocell_cubes stereocell_scene stereocell_objects
                   stereocell_cloud stereocell_stereo stereocell_rectify
                   stereocell_io)
