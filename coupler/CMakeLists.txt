add_subdirectory(mapping)
add_subdirectory(acceleration)
