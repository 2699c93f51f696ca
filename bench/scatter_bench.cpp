// The scatter stage on a 2 km x 2 km world: three species (trees, bushes,
// grass), about a million instances, every candidate cast onto a 2-million-
// triangle ground and every placed mesh tested exactly against its neighbours.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <memory>

#include "bench/fbm.h"
#include "mesh/distance.h"
#include "scatter/scatter.h"

using namespace worldsmith;

namespace {

struct Ground {
  mesh::Heightfield field = bench::fbm_field(2001, 120.0);  // 1 m samples, 120 m of relief
  std::unique_ptr<scatter::GroundScene> scene;
  Ground() {
    // The ground as LOD0 would ship it at this relief: a 2 m grid, two triangles a cell (2 M triangles).
    scatter::TriangleSoup soup;
    const int n = 1001;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) soup.positions.push_back({2.0 * i, 2.0 * j, double(field.at(2 * i, 2 * j))});
    for (int j = 0; j + 1 < n; ++j)
      for (int i = 0; i + 1 < n; ++i) {
        const auto a = std::uint32_t(j * n + i), b = a + 1, c = a + std::uint32_t(n), d = c + 1;
        soup.triangles.push_back({a, b, d});
        soup.triangles.push_back({a, d, c});
      }
    scene = std::make_unique<scatter::GroundScene>(soup, scatter::TriangleSoup{}, std::array<double, 2>{0.0, 0.0});
  }
};

const Ground& ground() {
  static const Ground g;  // built once, outside the timing
  return g;
}

scatter::ScatterInput million() {
  scatter::ScatterInput in;
  in.heights = &ground().field;
  in.ground = ground().scene.get();
  for (const char* a : {"tree", "bush", "grass"}) in.assets.push_back(*scatter::builtin_asset(a));
  scatter::SpeciesRules trees, bushes, grass;
  trees.name = "trees", trees.asset = 0, trees.density = 0.03, trees.spacing = 4.0, trees.priority = 2;
  trees.priority_radius = 1.0, trees.slope_deg = {0.0, 35.0}, trees.scale = {0.8, 1.2}, trees.seed = 1;
  bushes.name = "bushes", bushes.asset = 1, bushes.density = 0.06, bushes.spacing = 2.0, bushes.priority = 1;
  bushes.scale = {0.5, 1.0}, bushes.align = 0.5, bushes.seed = 2;
  grass.name = "grass", grass.asset = 2, grass.density = 0.3, grass.spacing = 0.8, grass.align = 1.0;
  grass.scale = {0.7, 1.3}, grass.seed = 3;
  in.species = {trees, bushes, grass};
  return in;
}

}  // namespace

// Arg: threads.
static void BM_Scatter2kmMillion(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
  const auto in = million();
  scatter::ScatterResult r;
  for (auto _ : state) r = scatter::scatter(in);
  state.counters["instances"] = double(r.instances.size());
  for (std::size_t s = 0; s < r.stats.size(); ++s) state.counters[in.species[s].name] = double(r.stats[s].placed);
  state.counters["ground_rays"] = double(r.ground_rays);
  state.counters["ground_rays_per_s"] = double(r.ground_rays) / r.ground_seconds;
  state.counters["collision_rays"] = double(r.collision_rays);
  std::size_t collisions = 0;
  for (const auto& s : r.stats) collisions += s.rejected[int(scatter::Reason::collision)];
  state.counters["collision_rejects"] = double(collisions);
  const char* phases[] = {"t_candidates", "t_ground", "t_rules", "t_choice", "t_keep"};
  for (int p = 0; p < 5; ++p) {
    double t = 0.0;
    for (const auto& s : r.stats) t += s.phase_seconds[std::size_t(p)];
    state.counters[phases[p]] = t;
  }
  std::size_t rounds = 0;
  for (const auto& s : r.stats) rounds = std::max(rounds, s.rounds);
  state.counters["max_rounds"] = double(rounds);
}
BENCHMARK(BM_Scatter2kmMillion)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// How far water is from each sample (a species' water_distance) on a 4097²
// field with a round lake and a winding river, on 1 and 2 threads.
void BM_WaterDistance4097(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
  const int n = 4097;
  std::vector<std::uint8_t> water(std::size_t(n) * n, 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      water[std::size_t(j) * n + std::size_t(i)] =
          std::hypot(i - 1200.0, j - 2500.0) < 400.0 || std::abs(j - 1500.0 - 300.0 * std::sin(i / 400.0)) < 6.0;
  std::size_t near = 0;
  for (auto _ : state) {
    const auto in = mesh::within_distance(water, n, n, 0.5, 0.0, 5.0);
    near = 0;
    for (const auto v : in) near += v;
  }
  state.counters["within_5m"] = double(near);
}
BENCHMARK(BM_WaterDistance4097)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
