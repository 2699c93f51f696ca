// PNG encoding of the benchmark terrain's heightmap (smooth) and of its slope
// mask (noisy low bytes), in libpng's adaptive filtering and in the settings
// chosen for each (exporters::PngContent; docs/PERFORMANCE.md, "PNG filters
// by content"). One image at a time, on one thread, as the build encodes
// each file.
#include <benchmark/benchmark.h>

#include "bench/fbm.h"
#include "exporters/png.h"
#include "terrain/masks.h"

using namespace worldsmith;

namespace {

constexpr int kSize = 2017;

const std::vector<std::uint16_t>& heightmap() {
  static const auto v = bench::fbm_heightmap16(kSize);
  return v;
}

const std::vector<std::uint16_t>& slope() {
  static const auto v = [] {
    const auto field = bench::fbm_field(kSize, 400.0);
    const auto rows = terrain::shape_mask_rows(field);
    std::vector<std::uint16_t> out(std::size_t(kSize) * kSize);
    for (int j = 0; j < kSize; ++j) rows[0].row(j, out.data() + std::size_t(j) * kSize);
    return out;
  }();
  return v;
}

// The image by its maker, so that none is made unless its benchmark runs.
void encode(benchmark::State& state, const std::vector<std::uint16_t>& (*make)(), exporters::PngContent content) {
  const auto& image = make();
  std::size_t bytes = 0;
  for (auto _ : state) bytes = exporters::encode_png_gray16(kSize, kSize, image, content).size();
  state.counters["bytes"] = double(bytes);
  state.counters["of_raw"] = double(bytes) / (double(image.size()) * 2.0);
}

}  // namespace

BENCHMARK_CAPTURE(encode, heightmap_adaptive, &heightmap, exporters::PngContent::picture)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(encode, heightmap_smooth, &heightmap, exporters::PngContent::smooth)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(encode, slope_adaptive, &slope, exporters::PngContent::picture)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(encode, slope_noisy, &slope, exporters::PngContent::noisy)->Unit(benchmark::kMillisecond);
