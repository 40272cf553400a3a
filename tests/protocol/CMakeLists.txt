fsi_add_gtest(test_codec SOURCES test_codec.cpp LIBS fsi::codec fsi::transport)
