#include "pipeline/plan_command.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "exporters/files.h"
#include "exporters/landscape.h"
#include "mesh/error.h"
#include "pipeline/build.h"
#include "pipeline/terrain_meshes.h"
#include "terrain/erosion.h"

namespace worldsmith::pipeline {

namespace {

const char* scope_name(StageScope s) {
  switch (s) {
    case StageScope::global:
      return "global";
    case StageScope::tile:
      return "tile";
    default:
      return "merge";
  }
}

std::vector<std::uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

}  // namespace

std::string tile_plan_json(const WorldSpec& spec, int tile_quads) {
  const auto layout = *exporters::landscape_layout(spec.width, spec.height);
  const int mesh_quads = spec.exports.meshes.tile_quads.value_or(
      default_tile_quads(layout.quads_per_section * layout.sections_per_component));
  if (tile_quads == 0) tile_quads = mesh_quads * std::max(1, 2048 / mesh_quads);
  if (tile_quads <= 0 || tile_quads % mesh_quads != 0)
    throw InputError("--tile-size: expected a positive multiple of the world's mesh tiles (" +
                     std::to_string(mesh_quads) + " quads), got " + std::to_string(tile_quads));
  const int halo = spec.erosion ? terrain::fine_halo(*spec.erosion) : 0;
  const int qx = spec.width - 1, qy = spec.height - 1;  // quads
  const int nx = (qx + tile_quads - 1) / tile_quads, ny = (qy + tile_quads - 1) / tile_quads;
  nlohmann::ordered_json j;
  j["format"] = "worldsmith tile plan 1";
  j["spec"] = "spec.json";
  j["source"] = spec.source;  // relative paths in it (assets, heightmaps) are relative to its folder
  j["spec_sha256"] = exporters::sha256_hex(bytes_of(spec.normalised_json));
  j["world"] = {{"samples", {spec.width, spec.height}}, {"spacing_m", spec.spacing}};
  j["tile_quads"] = tile_quads;
  j["mesh_tile_quads"] = mesh_quads;
  j["halo_samples"] = halo;
  j["grid"] = {nx, ny};
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (const BuildStage& s : build_stages())
    if (s.runs(spec)) stages.push_back({{"name", s.name}, {"scope", scope_name(s.scope)}});
  j["stages"] = stages;
  // Tiles row by row from the south-west; a core holds its samples [x0, x1] x [y0, y1] (shared borders included).
  nlohmann::ordered_json tiles = nlohmann::ordered_json::array();
  for (int ty = 0; ty < ny; ++ty)
    for (int tx = 0; tx < nx; ++tx) {
      const int x0 = tx * tile_quads, y0 = ty * tile_quads;
      const int x1 = std::min(qx, x0 + tile_quads), y1 = std::min(qy, y0 + tile_quads);
      tiles.push_back(
          {{"index", ty * nx + tx},
           {"core", {x0, y0, x1, y1}},
           {"read",
            {std::max(0, x0 - halo), std::max(0, y0 - halo), std::min(qx, x1 + halo), std::min(qy, y1 + halo)}}});
    }
  j["tiles"] = tiles;
  // The jobs: the global one, an array of one job per tile (its index from
  // SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX), then the merge.
  j["jobs"] = {{"global", 1}, {"tile_array", nx * ny}, {"merge", 1}};
  return j.dump(1) + "\n";
}

void run_plan_command(const WorldSpec& spec, const PlanCommand& command) {
  const std::string plan = tile_plan_json(spec, command.tile_quads);  // refused before anything is written
  exporters::OutputDir out(command.out_dir, exporters::OutputDir::Build{});
  out.write("spec.json", spec.normalised_json + "\n");
  out.write("plan.json", plan);
  out.remove_stale();
}

}  // namespace worldsmith::pipeline
