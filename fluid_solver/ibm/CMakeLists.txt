# The immersed-boundary library (issue 5): kernel, markers, interpolation/spreading, multi-direct
# forcing, rigid-body loads and motion, deformable marker sets, scene factory.
add_library(fsi_fluid_ibm
  markers.cpp transfer.cpp body.cpp series.cpp immersed_boundary.cpp enclosed_fluid.cpp factory.cpp)
target_include_directories(fsi_fluid_ibm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_link_libraries(fsi_fluid_ibm PUBLIC fsi::scene fsi::io nlohmann_json::nlohmann_json)
if(TARGET fsi::fluid_grid)
  target_link_libraries(fsi_fluid_ibm PUBLIC fsi::fluid_grid)
endif()
add_library(fsi::fluid_ibm ALIAS fsi_fluid_ibm)
