# The programs' command-line parsing (CLI11 compiled once, run once per process: -O1, see the top level).
add_library(fsi_cli cli.cpp)
target_include_directories(fsi_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fsi_cli PRIVATE CLI11::CLI11 fsi::io)  # io/process_args.hpp: the participants' common options
add_library(fsi::cli ALIAS fsi_cli)
