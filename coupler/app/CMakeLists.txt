add_executable(fsi-coupler main.cpp)
target_link_libraries(fsi-coupler PRIVATE fsi::coupler_core CLI11::CLI11)
# richer mappings from coupler/mapping/ (another room): it provides
#   void fsi::coupler::register_mappings(fsi::coupler::MappingRegistry&)
if(TARGET fsi_mapping)
  target_sources(fsi-coupler PRIVATE mapping_adapter.cpp)
  target_link_libraries(fsi-coupler PRIVATE fsi_mapping)
  target_compile_definitions(fsi-coupler PRIVATE FSI_HAVE_MAPPING_LIB)
endif()
