# fluid_solver/: the flow solver library (no messaging), the IBM library, and the fluid participant.
add_library(fsi_fluid_grid INTERFACE)
target_include_directories(fsi_fluid_grid INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsi_fluid_grid INTERFACE nlohmann_json::nlohmann_json)
add_library(fsi::fluid_grid ALIAS fsi_fluid_grid)
add_subdirectory(ibm)
