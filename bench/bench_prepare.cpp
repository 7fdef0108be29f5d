// The shared preparation of a global plan (prepare_planning_input: the
// frontiers, the passable cells and one geodesic field per robot) on a
// half-explored 480 x 480 map, and its stages one by one, in Google
// Benchmark. The anchor is the full march a field cost before the
// preparation stopped it at the last cell a planner reads
// (Stage/field_full against Stage/field_until, run side by side).
//   bench_prepare [--benchmark_filter=...] (scene mp3d-large:3, as bench_planning)
#include <benchmark/benchmark.h>

#include "../tests/unit/planning/planning_fixture.hpp"
#include "comap/mapping/frontiers.hpp"
#include "comap/referee/coverage.hpp"
#include "comap/planning/fmm.hpp"
#include "comap/planning/global_planner.hpp"
#include "comap/planning/observation.hpp"

using namespace comap;

namespace {

using planning::testing::half_explored;

void Prepare(benchmark::State& state) {
  const auto& f = half_explored(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(planning::prepare_planning_input(f.map, f.robots));
}
BENCHMARK(Prepare)->Arg(3)->Arg(16)->Unit(benchmark::kMillisecond);

// For the planner "neural": the fields marched to the 20.02 m its observation
// reads (planning::field_horizon_m), against Prepare/3's whole fields.
void Prepare_to_the_neural_horizon(benchmark::State& state) {
  const auto& f = half_explored(3);
  planning::PrepareOptions prep;
  prep.field_horizon_m = planning::field_horizon_m({});
  for (auto _ : state) benchmark::DoNotOptimize(planning::prepare_planning_input(f.map, f.robots, prep));
}
BENCHMARK(Prepare_to_the_neural_horizon)->Unit(benchmark::kMillisecond);

void PrepareAndObserve(benchmark::State& state) {
  const auto& f = half_explored(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    const auto in = planning::prepare_planning_input(f.map, f.robots);
    benchmark::DoNotOptimize(planning::make_observation(in));
  }
}
BENCHMARK(PrepareAndObserve)->Arg(3)->Unit(benchmark::kMillisecond);

void Observe(benchmark::State& state) {
  const auto in = planning::prepare_planning_input(half_explored(3).map, half_explored(3).robots);
  for (auto _ : state) benchmark::DoNotOptimize(planning::make_observation(in));
}
BENCHMARK(Observe)->Unit(benchmark::kMillisecond);

// The stages, on the same map.
void Stage_frontiers(benchmark::State& state) {
  const auto in = planning::prepare_planning_input(half_explored(3).map, half_explored(3).robots);
  for (auto _ : state) benchmark::DoNotOptimize(mapping::extract_frontiers(in.static_map));
}
BENCHMARK(Stage_frontiers)->Unit(benchmark::kMillisecond);

void Stage_passable(benchmark::State& state) {
  const auto in = planning::prepare_planning_input(half_explored(3).map, half_explored(3).robots);
  for (auto _ : state) benchmark::DoNotOptimize(planning::passable_cells(in.static_map));
}
BENCHMARK(Stage_passable)->Unit(benchmark::kMillisecond);

void Stage_field_full(benchmark::State& state) {
  const auto in = planning::prepare_planning_input(half_explored(3).map, half_explored(3).robots);
  const auto& g = in.map.geometry();
  planning::FastMarching fm;
  GridMap<float> field;
  const Cell start = g.world_to_cell(in.robots[0].pose.translation());
  for (auto _ : state) fm.solve(in.passable, {start}, field);
  std::size_t reached = 0;
  for (const float v : field.data()) reached += std::isfinite(v);
  state.counters["cells"] = static_cast<double>(reached);
  state.counters["ns_per_cell"] = benchmark::Counter(static_cast<double>(reached) * 1e-9,
                                                     benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(Stage_field_full)->Unit(benchmark::kMillisecond);

void Stage_field_until(benchmark::State& state) {
  const auto in = planning::prepare_planning_input(half_explored(3).map, half_explored(3).robots);
  const auto& g = in.map.geometry();
  std::vector<Cell> targets;
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    if (in.frontiers.cells.data()[i] && std::isfinite(in.robot_fields[0].data()[i])) targets.push_back(g.cell_of_index(i));
  planning::FastMarching fm;
  GridMap<float> field;
  const Cell start = g.world_to_cell(in.robots[0].pose.translation());
  for (auto _ : state) fm.solve_until(in.passable, {start}, targets, field);
}
BENCHMARK(Stage_field_until)->Unit(benchmark::kMillisecond);

void Stage_copy_maps(benchmark::State& state) {
  const auto& f = half_explored(3);
  for (auto _ : state) {
    OccupancyMap a = f.map, b = f.map;
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
  }
}
BENCHMARK(Stage_copy_maps)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
