#include "comap/neural/threads.hpp"

#include <dlfcn.h>
#include <torch/torch.h>

#include <algorithm>

namespace comap::neural {

bool use_threads(int threads) {
  torch::set_num_threads(std::max(1, threads));
  using SetThreads = void (*)(int);
  auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (set) set(1);
  return set != nullptr;
}

}  // namespace comap::neural
