fsi_add_gtest(test_mapping SOURCES test_mapping.cpp test_kdtree.cpp test_from_scene.cpp LIBS fsi::mapping)
