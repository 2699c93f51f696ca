#include "pipeline/terrain_meshes.h"

#include <algorithm>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <mutex>

#include "mesh/error.h"
#include "mesh/terrain_mesh.h"

namespace worldsmith::pipeline {

std::vector<LodRequest> default_lods(const mesh::Heightfield& field) {
  const auto [lo, hi] = field.range();
  const double relief = std::max(double(hi) - double(lo), 1e-3);
  const double lod0 = std::max(0.01, std::exp2(std::round(std::log2(relief / 1000.0))));
  std::vector<LodRequest> lods;
  for (int k = 0; k < 4; ++k) lods.push_back({lod0 * std::exp2(2.0 * k), std::nullopt});
  return lods;
}

int default_tile_quads(int component_quads) { return std::max(1, 512 / component_quads) * component_quads; }

namespace {

// The smallest error whose mesh fits the budget, by a bracketing secant search
// on log(error) against log(triangles); every trial is a full, real meshing.
mesh::LodMesh mesh_to_budget(const mesh::Heightfield& field, const mesh::MeshTiling& tiling, std::size_t budget,
                             float skirt, const mesh::Holes* holes, double& bound_found) {
  const auto [lo, hi] = field.range();
  const double relief = std::max(double(hi) - double(lo), 1e-3);
  double ok_error = relief * 1.01;  // meets any budget of 2 triangles per tile
  const auto at = [&](double e) { return exporters::mesher_bound(e, field.spacing(), holes != nullptr); };
  mesh::LodMesh ok = mesh::mesh_lod(field, tiling, at(ok_error).max_error, skirt, {}, {}, holes, at(ok_error).grid);
  if (ok.triangles() > budget)
    throw InputError("--max-triangles " + std::to_string(budget) + " is impossible: the coarsest mesh of these " +
                     std::to_string(tiling.nx * tiling.ny) + " tiles has " + std::to_string(ok.triangles()) +
                     " triangles");
  double bad_error = 0.0;
  std::size_t ok_count = ok.triangles(), bad_count = 0;
  double guess = relief / 1000.0;
  for (int trial = 0; trial < 14; ++trial) {
    if (bad_error > 0.0 && ok_error / bad_error < 1.002) break;
    if (!(guess < ok_error && guess > bad_error))
      guess = bad_error > 0.0 ? std::sqrt(ok_error * bad_error) : ok_error / 8.0;
    mesh::LodMesh m = mesh::mesh_lod(field, tiling, at(guess).max_error, skirt, {}, {}, holes, at(guess).grid);
    const std::size_t n = m.triangles();
    if (n <= budget) {
      ok_error = guess, ok_count = n, ok = std::move(m);
      if (double(n) >= 0.995 * double(budget)) break;
    } else {
      bad_error = guess, bad_count = n;
    }
    // Triangles fall roughly as a power of the error: interpolate in log-log.
    const double e1 = ok_error, n1 = double(std::max<std::size_t>(ok_count, 1));
    const double e2 = bad_error > 0.0 ? bad_error : guess, n2 = double(bad_error > 0.0 ? bad_count : n);
    const double slope = (e1 != e2 && n1 != n2) ? (std::log(n1) - std::log(n2)) / (std::log(e1) - std::log(e2)) : -1.0;
    guess = std::exp(std::log(e1) + (std::log(double(budget)) - std::log(n1)) / std::min(slope, -0.1));
  }
  bound_found = ok_error;
  return ok;
}

}  // namespace

std::vector<MeshedLod> build_terrain_meshes(const mesh::Heightfield& field, const TerrainMeshOptions& options,
                                            const std::string& generator, const std::function<void(double)>& progress,
                                            const mesh::AwaitSamples& await) {
  const mesh::MeshTiling tiling = mesh::mesh_tiling(field.width(), field.height(), options.tile_quads);
  const std::size_t levels = options.lods.size();
  std::vector<MeshedLod> out(levels);
  // The levels run side by side: one level's serial steps (the GLB assembly)
  // overlap another's parallel ones. Each is a pure function of the field.
  std::vector<std::atomic<double>> done(levels);
  std::mutex report;
  auto advance = [&](std::size_t k, double f) {
    done[k] = f;
    if (!progress) return;
    double sum = 0.0;
    for (const auto& d : done) sum += d;
    std::lock_guard lock(report);
    progress(sum / double(levels));
  };
  tbb::parallel_for(std::size_t(0), levels, [&](std::size_t k) {
    const LodRequest& r = options.lods[k];
    double bound = r.max_error.value_or(0.0);
    const auto asked = exporters::mesher_bound(bound, field.spacing(), options.holes != nullptr);
    if (r.max_triangles && await)
      await(mesh::Rect{0, 0, field.width(), field.height()});  // the search needs the relief
    mesh::LodMesh lod = r.max_triangles
                            ? mesh_to_budget(field, tiling, *r.max_triangles, options.skirt_depth, options.holes, bound)
                            : mesh::mesh_lod(
                                  field, tiling, asked.max_error, options.skirt_depth,
                                  [&](double f) { advance(k, 0.6 * f); }, await, options.holes, asked.grid);
    out[k] = {r, exporters::terrain_lod_glb(
                     field, lod, int(k), bound, options.draco, generator,
                     options.base_color_png ? options.base_color_png(int(k)) : std::vector<std::uint8_t>{})};
    advance(k, 1.0);
  });
  return out;
}

}  // namespace worldsmith::pipeline
