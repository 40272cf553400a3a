fsi_add_gtest(test_acceleration SOURCES test_acceleration.cpp test_incremental_qr.cpp test_from_scene.cpp LIBS fsi::acceleration)
