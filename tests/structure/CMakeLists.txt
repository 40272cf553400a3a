fsi_add_gtest(test_structure SOURCES test_structure.cpp LIBS fsi::structure_run fsi::structure)
target_compile_definitions(test_structure PRIVATE FSI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
