fsi_add_gtest(test_acceleration SOURCES test_acceleration.cpp test_incremental_qr.cpp LIBS fsi::acceleration)
