// Noise throughput on the ANCHORS.md grid: 4033 x 4033 samples, frequency
// 0.0015 per sample, one thread. Reported as samples per second.
#include <benchmark/benchmark.h>

#include <vector>

#include "terrain/noise.h"

using namespace worldsmith;

namespace {

constexpr int kSide = 4033;

void run_grid(benchmark::State& state, terrain::NoiseBasis basis, int octaves) {
  std::vector<float> xs(kSide), ys(kSide), acc(kSide);
  for (int i = 0; i < kSide; ++i) xs[std::size_t(i)] = float(i);
  for (auto _ : state) {
    for (int j = 0; j < kSide; ++j) {
      std::fill(ys.begin(), ys.end(), float(j));
      std::fill(acc.begin(), acc.end(), 0.0f);
      terrain::Octave o;
      o.frequency = 0.0015f;
      for (int k = 0; k < octaves; ++k) {
        o.seed = std::uint32_t(k);
        terrain::accumulate_octave(basis, terrain::OctaveShape::plain, o, xs.data(), ys.data(), xs.size(), acc.data());
        o.frequency *= 2.0f;
        o.amplitude *= 0.5f;
      }
      benchmark::DoNotOptimize(acc.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(kSide) * kSide);
  state.counters["octave_samples_per_s"] =
      benchmark::Counter(double(state.iterations()) * kSide * double(kSide) * octaves, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK_CAPTURE(run_grid, perlin_1_octave, terrain::NoiseBasis::perlin, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run_grid, perlin_fbm_8_octaves, terrain::NoiseBasis::perlin, 8)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run_grid, simplex_1_octave, terrain::NoiseBasis::simplex, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run_grid, value_1_octave, terrain::NoiseBasis::value, 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(run_grid, cellular_1_octave, terrain::NoiseBasis::cellular_f1, 1)->Unit(benchmark::kMillisecond);
