fsi_add_gtest(test_ibm SOURCES test_kernel.cpp test_transfer.cpp test_transfer_stretched.cpp test_forcing.cpp test_enclosed_fluid.cpp test_scene_options.cpp LIBS fsi::fluid_ibm fsi::fluid)
# The flow solver with the IBM: Schäfer–Turek 2D-1 at D/h = 20 (about a minute on 2 cores).
# The settling disk (Glowinski et al. 2001) at D/h = 8 with the free-body update (about a second).
fsi_add_gtest(test_ibm_flow SOURCES test_schafer_turek.cpp test_settling.cpp LIBS fsi::fluid_ibm fsi::fluid LABELS integration)
