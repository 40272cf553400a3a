# FSI: the participants' coupling interfaces and the whole conversion chain (unit), and a short
# coupled flap over loopback (integration).
fsi_add_gtest(test_fsi_interface SOURCES test_fsi_interface.cpp LIBS fsi::fluid_interface fsi::structure_interface)
if(TARGET fsi_mapping)
  fsi_add_gtest(test_fsi_conversion SOURCES test_fsi_conversion.cpp
                LIBS fsi::coupler_core fsi_mapping fsi::fluid_interface fsi::structure_interface)
endif()
