fsi_add_gtest(test_beam SOURCES test_beam.cpp LIBS fsi::beam)
