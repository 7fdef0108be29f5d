add_subdirectory(unit/core)
add_subdirectory(unit/sim)
add_subdirectory(integration)
