// The erosion passes, cells per second, beside a straightforward reference:
// the textbook priority-flood on a binary heap (std::priority_queue), as
// Barnes et al. 2014 write it, against ours on a radix heap.
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <map>
#include <span>

#include "bench/fbm.h"
#include "terrain/drainage.h"
#include "terrain/erosion.h"
#include "terrain/flood_reference.h"

using namespace worldsmith;

namespace {

const mesh::Heightfield& field(int size) {
  static std::map<int, mesh::Heightfield> fields;
  auto it = fields.find(size);
  if (it == fields.end()) it = fields.emplace(size, bench::fbm_field(size, 400.0)).first;
  return it->second;
}

void set_cells(benchmark::State& state, double cells_per_iteration) {
  state.counters["cells/s"] = benchmark::Counter(cells_per_iteration, benchmark::Counter::kIsIterationInvariantRate);
}

void flood_radix_heap(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(terrain::priority_flood<float>(f.data(), f.width(), f.height()));
  set_cells(state, double(f.size()));
}

// The same without ε: each depression flat at its spill level.
void fill_exact(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(terrain::fill_depressions<float>(f.data(), f.width(), f.height()));
  set_cells(state, double(f.size()));
}

// The same by tiles of 512 to 1023 cells in parallel, joined by their watersheds' levels.
void fill_tiled(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(terrain::fill_depressions_tiled(f.data(), f.width(), f.height(), 512));
  set_cells(state, double(f.size()));
}

void flood_reference(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(terrain::textbook_flood<float>(f.data(), f.width(), f.height()));
  set_cells(state, double(f.size()));
}

// Receivers and the cells each drains (what the full-resolution drainage makes).
void drain_area(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  const auto filled = terrain::priority_flood<float>(f.data(), f.width(), f.height());
  for (auto _ : state) benchmark::DoNotOptimize(terrain::drain<float>(filled, f.width(), f.height(), 1.0));
  set_cells(state, double(f.size()));
}

// The same over the exact fill, whose flats drain by their own gradients
// (what drain_surface makes for the masks, landform and water).
void drain_area_flats(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  const auto filled = terrain::fill_depressions<float>(f.data(), f.width(), f.height());
  for (auto _ : state) benchmark::DoNotOptimize(terrain::drain<float>(filled, f.width(), f.height(), 1.0));
  set_cells(state, double(f.size()));
}

// The stack order over those receivers (what the coarse grid's erosion adds).
void drain_stack(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  const auto d = terrain::drain<float>(terrain::priority_flood<float>(f.data(), f.width(), f.height()), f.width(),
                                       f.height(), 1.0);
  for (auto _ : state) benchmark::DoNotOptimize(terrain::stack_order(d));
  set_cells(state, double(f.size()));
}

// The coarse grid's steps (flood, stack, stream power with deposition, creep, talus) for
// a world of the given size; cells x steps per second.
void coarse_steps(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  terrain::ErosionParams p;
  p.steps = 10;
  terrain::CoarseErosion c;
  for (auto _ : state) c = terrain::erode_coarse(f, {}, p);
  set_cells(state, double(c.width) * double(c.height) * p.steps);
}

// The full-resolution pass of the whole field: interpolation and the talus passes.
void fine_pass(benchmark::State& state) {
  const auto& f = field(int(state.range(0)));
  terrain::ErosionParams p;
  p.steps = 1;
  const auto coarse = terrain::erode_coarse(f, {}, p);
  mesh::Heightfield out = f;
  tbb::task_arena arena(int(state.range(1)));
  for (auto _ : state)
    arena.execute([&] { terrain::erode_fine(f, {0, 0, f.width(), f.height()}, {}, p, coarse, out); });
  set_cells(state, double(f.size()) * p.fine_talus_iterations);
}

}  // namespace

BENCHMARK(flood_radix_heap)->Arg(2017)->Arg(4097)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(fill_exact)->Arg(2017)->Arg(4097)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(fill_tiled)->Arg(2017)->Arg(4097)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(flood_reference)->Arg(2017)->Arg(4097)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(drain_area)->Arg(2017)->Arg(4097)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(drain_area_flats)->Arg(2017)->Arg(4097)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(drain_stack)->Arg(2017)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(coarse_steps)->Arg(2017)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(fine_pass)->Args({2017, 1})->Args({2017, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
