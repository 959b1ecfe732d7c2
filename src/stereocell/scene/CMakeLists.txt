stereocell_add_library(
  NAME stereocell_scene
  SRCS stage_model.cc scene_changes.cc
  PUBLIC_LINK_LIBS stereocell_objects stereocell_io opencv_imgproc)

stereocell_add_test(NAME scene/stage_model_test SRCS stage_model_test.cc
                    LINK_LIBS stereocell_scene Open3D::Open3D)
stereocell_add_test(NAME scene/scene_changes_test SRCS scene_changes_test.cc
                    LINK_LIBS stereocell_scene)
