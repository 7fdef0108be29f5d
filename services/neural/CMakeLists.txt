# comap::neural: the NeuralCoMapping actor and critics in libtorch. The only
# library that links Torch; comap::planning and every other library stay
# torch-free (graph.hpp is torch-free too, for an adapter from the map).
find_package(Torch REQUIRED)

comap_add_library(neural
  SOURCES src/graph.cpp src/network.cpp src/policy.cpp src/model_file.cpp
  PUBLIC_DEPS comap::core ${TORCH_LIBRARIES}
  PRIVATE_DEPS comap::planning)
