// Road planning on the 4033 x 4033 benchmark fBm (1 m spacing): one ~4 km road
// from (200, 200) to (3000, 3000), coarse-to-fine A* (16 m then 4 m cells).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <map>
#include <vector>

#include "bench/fbm.h"
#include "roads/plan.h"

using namespace worldsmith;

static const mesh::Heightfield& field(int relief) {
  static std::map<int, mesh::Heightfield> fields;  // built once per relief, outside the timing
  auto it = fields.find(relief);
  if (it == fields.end()) it = fields.emplace(relief, bench::fbm_field(4033, relief)).first;
  return it->second;
}

// Args: relief in metres, max grade in per mille, Galin mask size (2 = 16 headings).
// At 1000 m of relief the field's mean slope is 86 %: no road within 8 % (or 12 %) leaves
// the start, and the benchmark measures how long the planner takes to prove it
// (reached = 0). The same fBm at 100 m of relief (mean slope 8.6 %) is the
// feasible 8 % case.
static void BM_PlanAstar4km(benchmark::State& state) {
  const mesh::Heightfield& f = field(int(state.range(0)));
  roads::PlanCosts costs;
  costs.max_grade = double(state.range(1)) / 1000.0;
  costs.mask = int(state.range(2));
  const std::vector<roads::Vec2> through{{200, 200}, {3000, 3000}};
  std::vector<roads::Vec2> road;
  bool reached = true;
  for (auto _ : state) {
    try {
      road = roads::plan_astar({&f, {}, {}}, through, costs);
    } catch (const roads::PlanError&) {
      reached = false;
    }
    benchmark::DoNotOptimize(road.data());
  }
  state.counters["reached"] = reached;
  if (!reached) return;
  const auto at_cell = roads::check_road(f, road, 4.0, costs.max_grade, costs.smoothing_m);
  state.counters["length_m"] = at_cell.length;
  state.counters["controls"] = double(road.size());
  state.counters["grade_4m"] = at_cell.max_grade;
  state.counters["grade_1m"] = roads::check_road(f, road, 1.0, costs.max_grade, costs.smoothing_m).max_grade;
  state.counters["grade_16m"] = roads::check_road(f, road, 16.0, costs.max_grade, costs.smoothing_m).max_grade;
  state.counters["max_cut_fill_m"] = std::max(at_cell.max_cut, at_cell.max_fill);
  state.counters["mean_cut_fill_m"] = at_cell.mean_cut_fill;
}
BENCHMARK(BM_PlanAstar4km)
    ->Args({1000, 80, 2})
    ->Args({1000, 120, 2})
    ->Args({100, 80, 2})
    ->Args({1000, 600, 3})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();
