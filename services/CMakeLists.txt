add_subdirectory(dds)
add_subdirectory(mapping)
add_subdirectory(planning)
