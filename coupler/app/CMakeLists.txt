add_executable(fsi-coupler main.cpp)
target_link_libraries(fsi-coupler PRIVATE fsi::coupler_core fsi::cli)
