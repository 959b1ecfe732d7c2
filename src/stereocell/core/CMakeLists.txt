stereocell_add_library(
  NAME stereocell_core
  SRCS error.cc log.cc parallel.cc process_memory.cc progress.cc
       select.cc stereo_rig.cc triangle_mesh.cc
  PUBLIC_LINK_LIBS opencv_core spdlog::spdlog Threads::Threads)

stereocell_add_test(NAME core/error_test SRCS error_test.cc
                    LINK_LIBS stereocell_core)
stereocell_add_test(NAME core/parallel_test SRCS parallel_test.cc
                    LINK_LIBS stereocell_core)
stereocell_add_test(NAME core/process_memory_test SRCS process_memory_test.cc
                    LINK_LIBS stereocell_core)
stereocell_add_test(NAME core/select_test SRCS select_test.cc
                    LINK_LIBS stereocell_core)
