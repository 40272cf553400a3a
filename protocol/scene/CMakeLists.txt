add_library(fsi_scene scene.cpp)
target_include_directories(fsi_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fsi_scene PUBLIC tomlplusplus::tomlplusplus)
add_library(fsi::scene ALIAS fsi_scene)
