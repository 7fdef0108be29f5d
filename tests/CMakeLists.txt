add_subdirectory(unit/core)
add_subdirectory(unit/sim)
add_subdirectory(unit/mapping)
add_subdirectory(integration)
