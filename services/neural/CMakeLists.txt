# comap::neural: the NeuralCoMapping actor and critics in libtorch (found in
# the root, cmake/ComapTorch.cmake). With comap::training the only libraries
# that link Torch; comap::planning and every other stay torch-free (graph.hpp
# is torch-free too, for an adapter from the map).

comap_add_library(neural
  SOURCES src/graph.cpp src/network.cpp src/policy.cpp src/model_file.cpp
  PUBLIC_DEPS comap::core ${TORCH_LIBRARIES}
  PRIVATE_DEPS comap::planning)
