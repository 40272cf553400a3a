# Co-rotational beam structure solver, laid out like the peridynamics one: the FE core `fsi::beam`
# (src/beam.cpp: no messaging, no files), the scene reading, output and standalone run
# (src/beam_app.cpp), the coupled participant adapter (adapter/) and the executable `fsi-beam` (app/).
add_library(fsi_beam src/beam.cpp)
target_include_directories(fsi_beam PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsi_beam PUBLIC Eigen3::Eigen PRIVATE fsi::io)  # io::fmt in messages
add_library(fsi::beam ALIAS fsi_beam)

add_library(fsi_beam_app src/beam_app.cpp)
target_link_libraries(fsi_beam_app PUBLIC fsi::beam fsi::scene fsi::io fsi::checkpoint)
add_library(fsi::beam_app ALIAS fsi_beam_app)

add_subdirectory(adapter)  # the coupled beam participant (docs/beam.md)
add_executable(fsi-beam app/main.cpp)
target_link_libraries(fsi-beam PRIVATE fsi::beam_adapter fsi_beam_app fsi::cli)
