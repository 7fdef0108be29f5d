add_subdirectory(unit/core)
add_subdirectory(integration)
