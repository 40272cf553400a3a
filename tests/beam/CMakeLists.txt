fsi_add_gtest(test_beam SOURCES test_beam.cpp LIBS fsi::beam)
fsi_add_gtest(test_beam_app SOURCES test_beam_app.cpp LIBS fsi::beam_app nlohmann_json::nlohmann_json LABELS integration)
target_compile_definitions(test_beam_app PRIVATE FSI_BEAM_EXE="$<TARGET_FILE:fsi-beam>")
add_dependencies(test_beam_app fsi-beam)
