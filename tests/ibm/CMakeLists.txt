fsi_add_gtest(test_ibm SOURCES test_kernel.cpp test_transfer.cpp test_forcing.cpp LIBS fsi::fluid_ibm)
