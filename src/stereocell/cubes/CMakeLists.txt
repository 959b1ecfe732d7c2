stereocell_add_library(
  NAME stereocell_cubes
  SRCS cube_model.cc lattice.cc repair.cc assembly.cc plan_check.cc
       cube_mesh.cc cube_picture.cc
  PUBLIC_LINK_LIBS stereocell_core opencv_core nlohmann_json::nlohmann_json
  opencv_imgproc
  PRIVATE_LINK_LIBS Open3D::Open3D)

stereocell_add_test(NAME cubes/cube_model_test SRCS cube_model_test.cc
                    LINK_LIBS stereocell_cubes)
stereocell_add_test(NAME cubes/assembly_test SRCS assembly_test.cc
                    test_shapes.cc LINK_LIBS stereocell_cubes Open3D::Open3D)
