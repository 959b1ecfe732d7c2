stereocell_add_library(
  NAME stereocell_eval
  SRCS disparity_metrics.cc middlebury_dataset.cc
  PUBLIC_LINK_LIBS stereocell_io)

stereocell_add_test(NAME eval/disparity_metrics_test
                    SRCS disparity_metrics_test.cc
                    LINK_LIBS stereocell_eval)
stereocell_add_test(NAME eval/middlebury_dataset_test
                    SRCS middlebury_dataset_test.cc
                    LINK_LIBS stereocell_eval stereocell_stereo)
