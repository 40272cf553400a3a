add_library(fsi_fluid_ibm factory.cpp)
target_include_directories(fsi_fluid_ibm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/.. ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_link_libraries(fsi_fluid_ibm PUBLIC fsi::scene nlohmann_json::nlohmann_json)
add_library(fsi::fluid_ibm ALIAS fsi_fluid_ibm)
