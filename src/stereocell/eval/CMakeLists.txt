stereocell_add_library(
  NAME stereocell_eval
  SRCS disparity_metrics.cc
  PUBLIC_LINK_LIBS stereocell_core)

stereocell_add_test(NAME eval/disparity_metrics_test
                    SRCS disparity_metrics_test.cc
                    LINK_LIBS stereocell_eval)
