fsi_add_gtest(test_mapping SOURCES test_mapping.cpp test_kdtree.cpp test_from_scene.cpp LIBS fsi::mapping)
fsi_add_gtest(study_mapping SOURCES study_rbf_support.cpp LIBS fsi::mapping LABELS study)
