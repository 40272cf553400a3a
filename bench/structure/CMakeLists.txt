add_executable(bench_structure bench_structure.cpp)
target_link_libraries(bench_structure PRIVATE fsi::structure benchmark::benchmark)
add_executable(bench_structure_lps bench_lps.cpp)
target_link_libraries(bench_structure_lps PRIVATE fsi::structure benchmark::benchmark)
add_executable(study_pd_stability study_pd_stability.cpp)  # docs/structure.md "Stability"
target_link_libraries(study_pd_stability PRIVATE fsi::structure)
