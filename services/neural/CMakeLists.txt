# comap::neural: the NeuralCoMapping actor and critics in libtorch (found in
# the root, cmake/ComapTorch.cmake), and the global planner "neural". With
# comap::training the only libraries that link Torch; comap::planning and
# every other stay torch-free (graph.hpp is torch-free too).

find_package(OpenCV REQUIRED COMPONENTS core imgproc)
comap_add_library(neural
  SOURCES src/graph.cpp src/network.cpp src/policy.cpp src/model_file.cpp src/planner.cpp src/threads.cpp src/archive.cpp src/ans.cpp
  PUBLIC_DEPS comap::core comap::planning ${TORCH_LIBRARIES}
  PRIVATE_DEPS ${OpenCV_LIBS} ${CMAKE_DL_LIBS})
target_compile_definitions(comap_neural PRIVATE COMAP_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
