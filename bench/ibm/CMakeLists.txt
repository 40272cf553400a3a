add_executable(bench_ibm bench_ibm.cpp)
target_link_libraries(bench_ibm PRIVATE fsi::fluid_ibm fsi::fluid benchmark::benchmark)
