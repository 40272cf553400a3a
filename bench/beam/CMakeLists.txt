add_executable(bench_beam bench_beam.cpp)
target_link_libraries(bench_beam PRIVATE fsi::beam benchmark::benchmark_main)
