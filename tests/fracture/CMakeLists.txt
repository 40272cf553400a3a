# Fracture tests: pre-cracks, fragments, contact, scene, output and a coarse Sneddon check
# (default, a few seconds); the Griffith failure-load check is a study (minutes).
fsi_add_gtest(test_fracture SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_fracture.cpp LIBS fsi::fracture fsi::structure)
fsi_add_gtest(test_fracture_study SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_fracture_study.cpp LIBS fsi::fracture fsi::structure
              LABELS study)
