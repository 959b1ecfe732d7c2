stereocell_add_library(
  NAME stereocell_stereo
  SRCS disparity.cc disparity_plane.cc disparity_refine.cc matcher.cc opencv_matcher.cc sgm.cc
       sgm_kernels.cc speckle.cc
  PUBLIC_LINK_LIBS stereocell_core stereocell_io opencv_calib3d opencv_imgproc
                   opencv_ximgproc)

stereocell_add_test(NAME stereo/opencv_matcher_test
                    SRCS opencv_matcher_test.cc
                    LINK_LIBS stereocell_stereo stereocell_eval stereocell_io)
stereocell_add_test(NAME stereo/sgm_test SRCS sgm_test.cc
                    LINK_LIBS stereocell_stereo)
if(STEREOCELL_BUILD_TESTS)
  # The fast kernels once more with AVX-512 turned off, so that the AVX2-only
  # cost rows are tested on a CPU that has AVX-512 too.
  add_test(NAME stereo/SgmFast.WithoutAvx512
           COMMAND stereo_sgm_test "--gtest_filter=SgmFast.*-*PeakMemory*")
  set_tests_properties(stereo/SgmFast.WithoutAvx512 PROPERTIES
                       ENVIRONMENT STEREOCELL_NO_AVX512=1 LABELS stereo)
endif()
stereocell_add_test(NAME stereo/sgm_stage_test SRCS sgm_stage_test.cc
                    LINK_LIBS stereocell_stereo stereocell_eval
                              stereocell_synth stereocell_rectify)
stereocell_add_test(NAME stereo/speckle_test SRCS speckle_test.cc
                    LINK_LIBS stereocell_stereo)
stereocell_add_test(NAME stereo/disparity_refine_test
                    SRCS disparity_refine_test.cc
                    LINK_LIBS stereocell_stereo)
stereocell_add_test(NAME stereo/matcher_test SRCS matcher_test.cc
                    LINK_LIBS stereocell_stereo stereocell_eval stereocell_io)
stereocell_add_test(NAME stereo/disparity_plane_test
                    SRCS disparity_plane_test.cc
                    LINK_LIBS stereocell_stereo)
