# structure_solver/fracture/: what the peridynamics core needs for fracture scenes — pre-cracks,
# fragments (connected pieces over intact bonds), a short-range contact force, fragment CSV
# output and the scene section. No messaging. Plus the LEFM/Sneddon validation tool.
add_library(fsi_fracture
  src/precrack.cpp
  src/fragments.cpp
  src/contact.cpp
  src/quasi_static.cpp
  src/fragment_output.cpp
  src/scene_setup.cpp
  src/validation.cpp
  src/crack_surface.cpp
  src/fracture_run.cpp)
target_include_directories(fsi_fracture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsi_fracture PUBLIC fsi::structure fsi::structure_run fsi::scene fsi::io)
target_compile_options(fsi_fracture PRIVATE -fno-math-errno)
add_library(fsi::fracture ALIAS fsi_fracture)

# Validation studies (mode-I Griffith plate, Sneddon pressurised crack): scripts/study_fracture.sh.
add_executable(fracture_study tools/fracture_study.cpp)
target_link_libraries(fracture_study PRIVATE fsi::fracture fsi::structure fsi::scene fsi::io CLI11::CLI11)
