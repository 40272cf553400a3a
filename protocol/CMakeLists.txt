# protocol/: scene reading (shared by every participant's adapter), the FlatBuffers schema,
# codec, ZeroMQ transport and participant API.
add_subdirectory(scene)
add_subdirectory(cli)
add_subdirectory(io)
foreach(sub schema transport participant checkpoint)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
