fsi_add_gtest(test_io SOURCES test_io.cpp LIBS fsi::io)
