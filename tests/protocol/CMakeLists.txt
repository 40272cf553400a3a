fsi_add_gtest(test_codec SOURCES test_codec.cpp LIBS fsi::codec fsi::transport)
fsi_add_gtest(test_buffer_pool SOURCES test_buffer_pool.cpp LIBS fsi::codec fsi::transport)
fsi_add_gtest(test_pid_cache SOURCES test_pid_cache.cpp LIBS fsi::transport ${CMAKE_DL_LIBS})
fsi_add_gtest(test_transport_endpoint SOURCES test_transport_endpoint.cpp LIBS fsi::transport)
