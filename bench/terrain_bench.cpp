// The whole terrain stage on examples/large/four-biotopes-4033.json (4033 x 4033,
// four biotopes, eight octaves each), at 1 and 2 threads.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "pipeline/spec.h"
#include "terrain/terrain.h"

using namespace worldsmith;
using namespace worldsmith::pipeline;

static void terrain_4033(benchmark::State& state) {
  const WorldSpec spec = load_world_spec(WORLDSMITH_SOURCE_DIR "/examples/large/four-biotopes-4033.json");
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(0)));
  for (auto _ : state) {
    terrain::Terrain t = terrain::generate_terrain(pipeline::terrain_params(spec), 256);
    benchmark::DoNotOptimize(t.heights.data().data());
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(spec.width) * spec.height);
}
BENCHMARK(terrain_4033)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
