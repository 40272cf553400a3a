add_executable(fsi-launch main.cpp launcher.cpp timing.cpp)
target_include_directories(fsi-launch PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fsi-launch PRIVATE fsi::scene fsi::checkpoint fsi::io fsi::cli nlohmann_json::nlohmann_json)
