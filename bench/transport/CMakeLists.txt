add_executable(bench_transport bench_transport.cpp)
target_link_libraries(bench_transport PRIVATE benchmark::benchmark fsi::coupler_core fsi::participant Threads::Threads)
