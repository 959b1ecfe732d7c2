stereocell_add_library(
  NAME stereocell_synth
  SRCS render.cc scene.cc stage.cc synthetic_rig.cc texture.cc
  PUBLIC_LINK_LIBS stereocell_calib opencv_calib3d opencv_imgproc)

stereocell_add_test(NAME synth/render_test SRCS render_test.cc
                    LINK_LIBS stereocell_synth stereocell_rectify)
# The renderer traces about 10 rays a pixel and every end-to-end test
# renders its ground truth with it: in the sanitizer build (-O1 elsewhere)
# it is compiled at -O2, instrumented all the same.
if(STEREOCELL_ENABLE_ASAN)
  target_compile_options(stereocell_synth PRIVATE -O2)
endif()

stereocell_add_test(NAME synth/stage_test SRCS stage_test.cc
                    LINK_LIBS stereocell_synth)
