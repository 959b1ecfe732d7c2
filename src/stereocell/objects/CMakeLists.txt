stereocell_add_library(
  NAME stereocell_objects
  SRCS assignment.cc detection.cc masks.cc matching.cc plane_parallax.cc shape.cc
       stage_objects.cc table_plane.cc table_tracker.cc
       score.cc stage_pipeline.cc
  PUBLIC_LINK_LIBS stereocell_calib stereocell_cloud stereocell_stereo
                   opencv_imgproc nlohmann_json::nlohmann_json)

stereocell_add_test(NAME objects/objects_test SRCS objects_test.cc
                    LINK_LIBS stereocell_objects)
stereocell_add_test(NAME objects/plane_parallax_test
                    SRCS plane_parallax_test.cc
                    LINK_LIBS stereocell_objects)
stereocell_add_test(NAME objects/table_tracker_test
                    SRCS table_tracker_test.cc
                    LINK_LIBS stereocell_objects stereocell_rectify
                              stereocell_synth)
stereocell_add_test(NAME objects/stage_pipeline_test
                    SRCS stage_pipeline_test.cc
                    LINK_LIBS stereocell_objects)
