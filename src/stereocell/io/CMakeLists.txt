stereocell_add_library(
  NAME stereocell_io
  SRCS file_util.cc image_io.cc json_file.cc mesh_file.cc middlebury_calib.cc
       pfm.cc
       point_cloud_file.cc
       rig_file.cc
       rig_yaml.cc
       ros_camera_info.cc
  PUBLIC_LINK_LIBS stereocell_core opencv_core opencv_imgcodecs
                   nlohmann_json::nlohmann_json)

stereocell_add_test(NAME io/file_util_test SRCS file_util_test.cc
                    LINK_LIBS stereocell_io opencv_calib3d)
stereocell_add_test(NAME io/rig_yaml_test SRCS rig_yaml_test.cc
                    LINK_LIBS stereocell_io opencv_calib3d)
stereocell_add_test(NAME io/middlebury_calib_test SRCS middlebury_calib_test.cc
                    LINK_LIBS stereocell_io opencv_calib3d)
stereocell_add_test(NAME io/pfm_test SRCS pfm_test.cc LINK_LIBS stereocell_io)
stereocell_add_test(NAME io/point_cloud_file_test SRCS point_cloud_file_test.cc
                    LINK_LIBS stereocell_io Open3D::Open3D)
