# fsi::Participant: the only thing a solver links to take part in a coupled run.
add_library(fsi_participant participant.cpp)
target_include_directories(fsi_participant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(fsi_participant PUBLIC fsi::codec fsi::transport)
add_library(fsi::participant ALIAS fsi_participant)
