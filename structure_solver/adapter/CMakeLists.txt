# The structure's coupling interface (no messaging) and the coupled PD participant (docs/fsi.md).
add_library(fsi_structure_interface interface.cpp)
target_include_directories(fsi_structure_interface PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(fsi_structure_interface PUBLIC fsi::structure)
add_library(fsi::structure_interface ALIAS fsi_structure_interface)

# coupled.cpp: the one loop; intact_body.cpp and coupled_fracture.cpp: the hooks of an intact body
# and of one that breaks (body_hooks.hpp)
add_library(fsi_structure_adapter coupled.cpp intact_body.cpp coupled_fracture.cpp)
target_link_libraries(fsi_structure_adapter PUBLIC fsi::structure_interface fsi::structure_run fsi::participant
                      fsi_fracture fsi::checkpoint)
add_library(fsi::structure_adapter ALIAS fsi_structure_adapter)
# coupled_fracture.cpp repeats coupled.cpp's file-local option reader: its own unit in a unity build
set_source_files_properties(coupled_fracture.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
