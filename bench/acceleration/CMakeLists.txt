# Benchmarks of coupler/acceleration and coupler/mapping (Google Benchmark).
add_executable(bench_acceleration bench_acceleration.cpp)
target_link_libraries(bench_acceleration PRIVATE fsi::acceleration benchmark::benchmark)
add_executable(bench_mapping bench_mapping.cpp)
target_link_libraries(bench_mapping PRIVATE fsi::mapping benchmark::benchmark)
