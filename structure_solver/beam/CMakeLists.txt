# Co-rotational beam structure solver (issue 7): the FE core `fsi::beam` (no messaging, no files)
# and the participant executable `fsi-beam` in app/.
add_library(fsi_beam src/beam.cpp)
target_include_directories(fsi_beam PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsi_beam PUBLIC Eigen3::Eigen)
add_library(fsi::beam ALIAS fsi_beam)

add_subdirectory(app)
