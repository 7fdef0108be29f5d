// One global plan of the planner "neural" with 3 robots on the half-explored
// 480 x 480 map of bench_prepare (mp3d-large:3), on one core: the whole plan
// (preparation, observation, network, assignment) and each part, beside
// CoScan's plan on the same input. CoScan is the anchor, not the same work:
// both turn one prepared input into one goal per robot, CoScan by geodesic
// costs and a TSP tour, neural by the network and a linear assignment.
// The actor's weights are seeded, not trained: they do not change the time.
//   bench_neural_plan [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>

#include "../tests/unit/planning/planning_fixture.hpp"
#include "comap/neural/model_file.hpp"
#include "comap/neural/planner.hpp"
#include "comap/neural/policy.hpp"
#include "comap/neural/threads.hpp"
#include "comap/planning/observation.hpp"

using namespace comap;

namespace {

using planning::testing::half_explored;

const neural::NeuralPlanner& planner() {
  static const auto p = [] {
    torch::manual_seed(1);
    neural::Actor actor;
    const auto file = std::filesystem::temp_directory_path() / ("bench_neural_plan_" + std::to_string(::getpid()) + ".pt");
    neural::save_actor(actor, file);
    neural::NeuralPlannerOptions o;
    o.model = file;
    auto made = std::make_unique<neural::NeuralPlanner>(o);
    std::filesystem::remove(file);
    return made;
  }();
  return *p;
}

// The preparation a planner gets in an episode: fields marched to its horizon.
planning::PrepareOptions preparation_for(const planning::GlobalPlanner& p) {
  planning::PrepareOptions o;
  o.field_horizon_m = p.field_horizon_m();
  return o;
}

const planning::PlanningInput& input() {
  static const auto in = planning::prepare_planning_input(half_explored(3).map, half_explored(3).robots);
  return in;
}

void Neural_whole_plan(benchmark::State& state) {
  const auto& f = half_explored(3);
  const auto prep = preparation_for(planner());
  for (auto _ : state) benchmark::DoNotOptimize(planner().plan(planning::prepare_planning_input(f.map, f.robots, prep)));
}
BENCHMARK(Neural_whole_plan)->Unit(benchmark::kMillisecond);

void Coscan_whole_plan(benchmark::State& state) {
  const auto& f = half_explored(3);
  const auto coscan = planning::make_global_planner("coscan");
  for (auto _ : state) benchmark::DoNotOptimize(coscan->plan(planning::prepare_planning_input(f.map, f.robots)));
}
BENCHMARK(Coscan_whole_plan)->Unit(benchmark::kMillisecond);

void Part_prepare(benchmark::State& state) {
  const auto& f = half_explored(3);
  const auto prep = preparation_for(planner());
  for (auto _ : state) benchmark::DoNotOptimize(planning::prepare_planning_input(f.map, f.robots, prep));
}
BENCHMARK(Part_prepare)->Unit(benchmark::kMillisecond);

// CoScan compares every robot with every frontier node: its fields are whole.
void Part_prepare_whole_fields(benchmark::State& state) {
  const auto& f = half_explored(3);
  for (auto _ : state) benchmark::DoNotOptimize(planning::prepare_planning_input(f.map, f.robots));
}
BENCHMARK(Part_prepare_whole_fields)->Unit(benchmark::kMillisecond);

void Neural_plan_prepared(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(planner().plan(input()));
}
BENCHMARK(Neural_plan_prepared)->Unit(benchmark::kMillisecond);

void Coscan_plan_prepared(benchmark::State& state) {
  const auto coscan = planning::make_global_planner("coscan");
  for (auto _ : state) benchmark::DoNotOptimize(coscan->plan(input()));
}
BENCHMARK(Coscan_plan_prepared)->Unit(benchmark::kMillisecond);

void Part_observation(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(planning::make_observation(input()));
}
BENCHMARK(Part_observation)->Unit(benchmark::kMillisecond);

/// The prepared input's graph as a batch of one, and the seeded actor.
struct Network {
  neural::GraphBatch batch = neural::make_batch({neural::graph_of(planning::make_observation(input()))});
  neural::Actor actor = [] {
    torch::manual_seed(1);
    return neural::Actor();
  }();
};

void Part_network_forward(benchmark::State& state) {
  Network n;
  const auto& batch = n.batch;
  c10::InferenceMode inference;
  for (auto _ : state) benchmark::DoNotOptimize(n.actor->forward(batch).logits);
  state.counters["robots"] = static_cast<double>(batch.robots.size(1));
  state.counters["frontier_nodes"] = static_cast<double>(batch.frontiers.size(1));
  state.counters["history_nodes"] = static_cast<double>(batch.history_robots.size(1) + batch.history_goals.size(1));
}
BENCHMARK(Part_network_forward)->Unit(benchmark::kMillisecond);

void Part_assignment(benchmark::State& state) {
  Network n;
  c10::InferenceMode inference;
  const auto logits = n.actor->forward(n.batch).logits;
  for (auto _ : state) benchmark::DoNotOptimize(neural::choose_deterministic(logits, n.batch));
}
BENCHMARK(Part_assignment)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  // One core: libtorch's pool and OpenBLAS's own (which torch's count does not reach).
  neural::use_threads(1);
  torch::set_num_interop_threads(1);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
