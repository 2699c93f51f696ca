// The mesh stage on the 4097 x 4097 benchmark fBm (1000 m of relief): the
// tiled greedy triangulation alone, and with the glTF/Draco export.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "bench/fbm.h"
#include "exporters/terrain_gltf.h"
#include "mesh/terrain_mesh.h"

using namespace worldsmith;

static const mesh::Heightfield& field() {
  static const mesh::Heightfield f = bench::fbm_field(4097, 1000.0);
  return f;
}

namespace {

// A LOD meshed to the bound a file of max_error needs (exporters::mesher_bound).
mesh::LodMesh lod_for_file(const mesh::Heightfield& f, const mesh::MeshTiling& tiling, double max_error, float skirt) {
  const auto b = exporters::mesher_bound(max_error, f.spacing(), false);
  return mesh::mesh_lod(f, tiling, b.max_error, skirt, {}, {}, nullptr, b.grid);
}

}  // namespace

// Args: error in cm, threads.
static void triangulate_4097(benchmark::State& state) {
  const double error = double(state.range(0)) / 100.0;
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::size_t(state.range(1)));
  const auto tiling = mesh::mesh_tiling(4097, 4097, 512);
  field();  // generated once, outside the timing
  std::size_t triangles = 0;
  for (auto _ : state) triangles = lod_for_file(field(), tiling, error, 0.0f).triangles();
  state.counters["triangles"] = double(triangles);
}
BENCHMARK(triangulate_4097)
    ->Args({100, 2})
    ->Args({500, 2})
    ->Args({100, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

static void export_glb_4097(benchmark::State& state) {
  const double error = double(state.range(0)) / 100.0;
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  const auto lod = lod_for_file(field(), mesh::mesh_tiling(4097, 4097, 512), error, 0.0f);
  std::size_t bytes = 0;
  for (auto _ : state) bytes = exporters::terrain_lod_glb(field(), lod, 0, error, true, "bench").bytes.size();
  state.counters["bytes"] = double(bytes);
}
BENCHMARK(export_glb_4097)->Arg(100)->Unit(benchmark::kMillisecond)->UseRealTime();
