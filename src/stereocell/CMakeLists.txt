# Modules in dependency order; each names only the targets below it.
add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(calib)
add_subdirectory(rectify)
add_subdirectory(stereo)
add_subdirectory(eval)
add_subdirectory(cloud)
add_subdirectory(synth)
