// Road planning on the 4033 x 4033 benchmark fBm (1 m spacing): one ~4 km road
// from (200, 200) to (3000, 3000), coarse-to-fine A* (16 m then 4 m cells).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "bench/fbm.h"
#include "mesh/terrain_mesh.h"
#include "roads/bridge.h"
#include "roads/carve.h"
#include "roads/plan.h"
#include "roads/road.h"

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
    ->Args({100, 80, 2})
    ->Args({1000, 600, 3})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

static const std::vector<roads::Vec2>& plan_8_percent() {
  static const auto plan =
      roads::plan_astar({&field(100), {}, {}}, std::vector<roads::Vec2>{{200, 200}, {3000, 3000}}, {});
  return plan;
}

// Rounding the planned path's corners to a radius of 14 m (twice a 7 m road's width).
static void BM_EaseCorners(benchmark::State& state) {
  std::vector<roads::Vec2> eased;
  for (auto _ : state) eased = roads::ease_tight_turns(plan_8_percent(), 14.0);
  state.counters["controls_in"] = double(plan_8_percent().size());
  state.counters["controls_out"] = double(eased.size());
}
BENCHMARK(BM_EaseCorners)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

// The planned 8 % road on the 100 m relief field, its deck split at 504-quad tile lines.
struct PlannedRoad {
  std::vector<roads::Vec2> points;
  roads::TileLines lines;
  roads::RoadParams params;
};
static const PlannedRoad& planned() {
  static const PlannedRoad r = [] {
    PlannedRoad p;
    p.points = roads::ease_tight_turns(plan_8_percent(), 14.0);
    for (int k = 504; k < 4032; k += 504) p.lines.x.push_back(k), p.lines.y.push_back(k);
    p.params.name = "bench";
    p.params.width = 7;
    return p;
  }();
  return r;
}

// Deck, carving (OpenVDB corridor field) and road mesh for that road; seconds per km as a counter.
static void BM_RoadCarveAndDeck(benchmark::State& state) {
  const PlannedRoad& p = planned();
  double km = 0, cut = 0, fill = 0, ground = 0;
  for (auto _ : state) {
    state.PauseTiming();
    mesh::Heightfield f = field(100);
    state.ResumeTiming();
    std::vector<roads::Road> rs{roads::build_road(f, p.params, p.points, p.lines)};
    const auto d = roads::carve_roads(f, rs);
    benchmark::DoNotOptimize(d.active_voxels());
    km = rs[0].length / 1000.0, cut = rs[0].max_cut, fill = rs[0].max_fill, ground = rs[0].ground_max_grade;
  }
  state.counters["km"] = km;
  state.counters["max_cut_m"] = cut;
  state.counters["max_fill_m"] = fill;
  state.counters["ground_grade_1m"] = ground;
  state.counters["controls"] = double(p.points.size());
  state.counters["s_per_km"] =
      benchmark::Counter(double(state.iterations()) * km, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
// The same road crossing a river (6 m wide, water 1 m under the ground there)
// every 500 m of x: the bridge plan (two water probes per centerline sample),
// the stretches between and each bridge; beside BM_RoadCarveAndDeck's deck.
static void BM_BridgesPlanAndBuild(benchmark::State& state) {
  const PlannedRoad& p = planned();
  const mesh::Heightfield& f = field(100);
  const roads::WaterProbe river = [&f](double x, double y, double radius) -> std::optional<double> {
    const double d = std::abs(std::fmod(x, 500.0) - 250.0);
    if (d > 3.0 + radius) return std::nullopt;
    return roads::ground_height(f, 250.0 + 500.0 * std::floor(x / 500.0), y) - 1.0;
  };
  std::size_t bridges = 0;
  double metres = 0;
  for (auto _ : state) {
    roads::RoadParts parts;
    const auto built = roads::build_bridged_road(f, p.params, p.points, p.lines, {}, nullptr, &river, parts);
    metres = 0;
    for (const auto& b : built.bridges) metres += b.length;
    bridges = built.bridges.size();
  }
  state.counters["bridges"] = double(bridges);
  state.counters["bridge_m"] = metres;
}
BENCHMARK(BM_BridgesPlanAndBuild)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

BENCHMARK(BM_RoadCarveAndDeck)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();

// LOD0 (0.25 m) of the carved field in 504-quad tiles, without (0) and with (1) the deck as constraints and hole.
static void BM_TerrainWithRoad(benchmark::State& state) {
  const PlannedRoad& p = planned();
  static const auto carved = [&] {
    mesh::Heightfield f = field(100);
    std::vector<roads::Road> rs{roads::build_road(f, p.params, p.points, p.lines)};
    roads::carve_roads(f, rs);
    std::vector<std::array<double, 3>> loop(rs[0].outline.points.begin(), rs[0].outline.points.end());
    return std::pair{std::move(f), mesh::Holes({loop})};
  }();
  const auto tiling = mesh::mesh_tiling(4033, 4033, 504);
  std::size_t tris = 0;
  for (auto _ : state) {
    const auto lod =
        mesh::mesh_lod(carved.first, tiling, 0.25, 0.0f, {}, {}, state.range(0) ? &carved.second : nullptr);
    tris = lod.triangles();
  }
  state.counters["triangles"] = double(tris);
}
BENCHMARK(BM_TerrainWithRoad)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->UseRealTime();
