# Fuzzing (issue 8). The libFuzzer harnesses need clang and are built by scripts/fuzz.sh; the
# inputs they found are kept in corpus/ and replayed here in the normal (g++) build.
fsi_add_gtest(test_fuzz_corpus SOURCES test_fuzz_corpus.cpp LIBS fsi::coupler_core)
target_include_directories(test_fuzz_corpus PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(test_fuzz_corpus PRIVATE FSI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
