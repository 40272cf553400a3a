# fluid_solver/: the flow solver library (no messaging), the IBM library, and the fluid participant.
add_library(fsi_fluid_grid INTERFACE)
target_include_directories(fsi_fluid_grid INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsi_fluid_grid INTERFACE nlohmann_json::nlohmann_json)
add_library(fsi::fluid_grid ALIAS fsi_fluid_grid)

# The flow solver core: operators, FFTW Poisson, RK3 + projection, and the scene-driven run loop.
add_library(fsi_fluid
  src/bc.cpp
  src/poisson.cpp
  src/operators.cpp
  src/flow_solver.cpp
  src/analytic.cpp
  src/scene_config.cpp
  src/run.cpp)
target_include_directories(fsi_fluid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsi_fluid PUBLIC fsi::fluid_grid fsi::scene fsi::io PkgConfig::FFTW3 OpenMP::OpenMP_CXX)
add_library(fsi::fluid ALIAS fsi_fluid)

add_subdirectory(ibm)
add_subdirectory(adapter)  # the coupled participant (docs/fsi.md)

# The fluid participant (standalone runs; the coupled adapter joins later).
add_executable(fsi-fluid app/main.cpp)
target_link_libraries(fsi-fluid PRIVATE fsi::fluid fsi::fluid_ibm fsi::scene fsi::io fsi::cli fsi::fluid_adapter)
