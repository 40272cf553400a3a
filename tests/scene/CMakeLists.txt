fsi_add_gtest(test_scene SOURCES test_scene.cpp LIBS fsi::scene)
