# structure_solver/: the bond-based peridynamics library (no messaging, no scene reading),
# the structure-only run (scene -> model -> output, a library class), and fsi-structure.
add_library(fsi_structure
  src/geometry.cpp
  src/pd_model.cpp
  src/pd_lps.cpp
  src/pd_linear_static.cpp
  src/pd_surface_tensor.cpp
  src/pd_stability.cpp
  src/analytic.cpp
  src/elastic_fe.cpp)
target_include_directories(fsi_structure PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsi_structure PUBLIC OpenMP::OpenMP_CXX PRIVATE Eigen3::Eigen fsi::io)  # io::fmt in messages
# sqrt in the force loop must vectorise: errno is never read.
target_compile_options(fsi_structure PRIVATE -fno-math-errno -O3)
add_library(fsi::structure ALIAS fsi_structure)

# StructureRun: reads [structure] of a scene, runs, writes .vtp/.pvd/CSV/summary.
add_library(fsi_structure_run
  src/scene_config.cpp
  src/structure_run.cpp)
target_link_libraries(fsi_structure_run PUBLIC fsi::structure fsi::scene fsi::io)
add_library(fsi::structure_run ALIAS fsi_structure_run)

add_subdirectory(adapter)  # the coupled participant (docs/fsi.md)
add_executable(fsi-structure app/main.cpp)
target_link_libraries(fsi-structure PRIVATE fsi::fracture fsi::structure_run fsi::structure fsi::scene fsi::io fsi::cli
                      fsi::structure_adapter)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/beam/CMakeLists.txt)
  add_subdirectory(beam)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fracture/CMakeLists.txt)
  add_subdirectory(fracture)
endif()
