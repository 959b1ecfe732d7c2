stereocell_add_library(
  NAME stereocell_synth
  SRCS render.cc scene.cc stage.cc synthetic_rig.cc texture.cc
  PUBLIC_LINK_LIBS stereocell_calib opencv_calib3d opencv_imgproc)

stereocell_add_test(NAME synth/render_test SRCS render_test.cc
                    LINK_LIBS stereocell_synth stereocell_rectify)
