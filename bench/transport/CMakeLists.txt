add_executable(bench_transport bench_transport.cpp)
target_link_libraries(bench_transport PRIVATE benchmark::benchmark fsi::coupler_core fsi::participant Threads::Threads)

# one conversion pass on one thread and on the coupler's two (PassPool)
add_executable(bench_conversion bench_conversion.cpp)
target_link_libraries(bench_conversion PRIVATE benchmark::benchmark fsi::coupler_core)
