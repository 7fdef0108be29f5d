#pragma once
// Shared helpers of the comap::neural tests: seeded actors and graphs, one
// thread (ctest runs test processes side by side), double precision where a
// comparison must be tight.

#include <gtest/gtest.h>
#include <torch/utils.h>

#include <cstdint>
#include <vector>

#include "comap/neural/network.hpp"

namespace comap::neural::test {

class NeuralTest : public ::testing::Test {
 protected:
  void SetUp() override {
    torch::set_num_threads(1);
    torch::manual_seed(7);
  }

  /// An actor with seeded weights, in double precision.
  static Actor double_actor(std::uint64_t seed, ActorConfig config = {}) {
    torch::manual_seed(seed);
    Actor actor(config);
    actor->to(torch::kFloat64);
    return actor;
  }

  static ActorOutput run(Actor& actor, const std::vector<Graph>& graphs) {
    return actor->forward(make_batch(graphs).to(torch::kFloat64));
  }
};

}  // namespace comap::neural::test
