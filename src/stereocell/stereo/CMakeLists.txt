stereocell_add_library(
  NAME stereocell_stereo
  SRCS disparity.cc disparity_refine.cc opencv_matcher.cc sgm.cc
       sgm_kernels.cc
  PUBLIC_LINK_LIBS stereocell_core opencv_calib3d opencv_imgproc)

stereocell_add_test(NAME stereo/opencv_matcher_test
                    SRCS opencv_matcher_test.cc
                    LINK_LIBS stereocell_stereo stereocell_eval stereocell_io)
stereocell_add_test(NAME stereo/sgm_test SRCS sgm_test.cc
                    LINK_LIBS stereocell_stereo)
stereocell_add_test(NAME stereo/sgm_stage_test SRCS sgm_stage_test.cc
                    LINK_LIBS stereocell_stereo stereocell_eval
                              stereocell_synth stereocell_rectify)
stereocell_add_test(NAME stereo/disparity_refine_test
                    SRCS disparity_refine_test.cc
                    LINK_LIBS stereocell_stereo)
