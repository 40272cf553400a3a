add_executable(bench_structure bench_structure.cpp)
target_link_libraries(bench_structure PRIVATE fsi::structure benchmark::benchmark)
