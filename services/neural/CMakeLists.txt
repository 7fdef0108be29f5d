# comap::neural: the NeuralCoMapping actor and critics in libtorch. The only
# library that links Torch; comap::planning and every other library stay
# torch-free (graph.hpp is torch-free too, for an adapter from the map).
find_package(Torch REQUIRED)
# Torch's imported targets are scoped to this directory, but comap::neural's
# public headers need them wherever it is linked (tests, bench): make them global.
get_directory_property(torch_imported_targets IMPORTED_TARGETS)
foreach(target IN LISTS torch_imported_targets)
  set_property(TARGET ${target} PROPERTY IMPORTED_GLOBAL TRUE)
endforeach()

comap_add_library(neural
  SOURCES src/graph.cpp src/network.cpp src/policy.cpp src/model_file.cpp
  PUBLIC_DEPS comap::core ${TORCH_LIBRARIES}
  PRIVATE_DEPS comap::planning)
