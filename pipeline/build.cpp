#include "pipeline/build.h"

#include <tbb/parallel_for.h>

#include <chrono>

#include "exporters/landscape.h"
#include "exporters/manifest.h"
#include "exporters/preview.h"
#include "pipeline/qa.h"
#include "pipeline/terrain.h"
#include "pipeline/terrain_meshes.h"
#include "worldsmith_version.h"

namespace worldsmith::pipeline {

void build_world(const WorldSpec& spec, const BuildOptions& options, Log& log) {
  using clock = std::chrono::steady_clock;
  exporters::ManifestInfo info;
  auto timed = [&](const std::string& name, auto&& body) {
    log.stage_begin(name);
    const auto t0 = clock::now();
    body();
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    log.stage_end(s);
    info.stages.push_back({name, s});
  };

  Terrain terrain;
  timed("terrain", [&] { terrain = generate_terrain(spec, options.tile_size, [&](double f) { log.progress(f); }); });

  exporters::OutputDir out(options.out_dir);
  std::vector<std::string> names;
  std::vector<std::array<std::uint8_t, 3>> colors;
  for (const auto& b : spec.biotopes) names.push_back(b.name), colors.push_back(b.color);
  const auto encoding = exporters::height_encoding_for(terrain.heights);
  std::optional<exporters::LandscapeTiling> tiling;
  if (spec.exports.landscape_tiles) {
    tiling = exporters::landscape_tiling(spec.width, spec.height, *spec.exports.landscape_tiles, "/export/landscape/tiles");
    if (tiling->nx * tiling->tile_width != spec.width || tiling->ny * tiling->tile_height != spec.height)
      info.notes.push_back("landscape/tiles cover the first " + std::to_string(tiling->nx * tiling->tile_width) + " x " +
                           std::to_string(tiling->ny * tiling->tile_height) + " samples (north-west corner) of " +
                           std::to_string(spec.width) + " x " + std::to_string(spec.height));
  }
  timed("export landscape", [&] { 
    exporters::write_landscape(out, terrain.heights, encoding, names, terrain.layers, tiling, [&](double f) { log.progress(f); });
  });
  timed("export previews", [&] { exporters::write_previews(out, terrain.heights, colors, terrain.layers, spec.exports.preview_max_size); });

  const auto layout = *exporters::landscape_layout(spec.width, spec.height);
  const MeshesSpec& ms = spec.exports.meshes;
  TerrainMeshOptions mesh_options;
  for (const auto& l : ms.lods)
    mesh_options.lods.push_back({l.max_error, l.max_triangles ? std::optional<std::size_t>(std::size_t(*l.max_triangles)) : std::nullopt});
  if (mesh_options.lods.empty()) mesh_options.lods = default_lods(terrain.heights);
  mesh_options.tile_quads = ms.tile_quads.value_or(default_tile_quads(layout.quads_per_section * layout.sections_per_component));
  mesh_options.skirt_depth = float(ms.skirt_depth);
  mesh_options.draco = ms.draco && !options.no_draco;
  timed("meshes", [&] {
    const auto lods = build_terrain_meshes(terrain.heights, mesh_options, std::string("worldsmith ") + WORLDSMITH_VERSION,
                                           [&](double f) { log.progress(f); });
    for (std::size_t k = 0; k < lods.size(); ++k) {
      const auto& g = lods[k].glb;
      const std::string path = "meshes/terrain_lod" + std::to_string(k) + ".glb";
      out.write(path, std::span(reinterpret_cast<const std::uint8_t*>(g.bytes.data()), g.bytes.size()));
      info.meshes.push_back({path, int(k), g.error_bound, g.max_error, g.triangles, g.tiles.size(), g.position_step,
                             lods[k].request.max_triangles});
    }
  });
  // The same checks `worldsmith qa` runs, on the files as written.
  std::vector<exporters::QaFileReport> qa;
  timed("qa", [&] {
    QaSettings settings;
    settings.heightfield = &terrain.heights;
    qa.resize(info.meshes.size());
    tbb::parallel_for(std::size_t(0), qa.size(), [&](std::size_t k) {
      const std::string& path = info.meshes[k].path;
      qa[k] = qa_file(exporters::read_file_bytes(out.root() + "/" + path), path, out.root(), settings);
    });
    out.write("qa/report.json", exporters::qa_json(qa));
    out.write("qa/report.html", exporters::qa_html(qa));
  });
  for (const auto& r : qa) {
    info.qa.push_back({r.path, r.passed(), {}});
    for (const auto* c : r.failed()) info.qa.back().failed_checks.push_back(c->name);
  }
  info.mesh_tile_quads = mesh_options.tile_quads;
  info.mesh_skirt_depth_m = ms.skirt_depth;

  info.world_name = spec.name;
  info.spec_sha256 = exporters::sha256_hex(
      std::span(reinterpret_cast<const std::uint8_t*>(spec.normalised_json.data()), spec.normalised_json.size()));
  for (const auto& f : spec.inputs) info.inputs.push_back({f.path, 0, f.sha256});
  info.biotopes = names;
  info.width = spec.width;
  info.height = spec.height;
  info.spacing = spec.spacing;
  info.encoding = encoding;
  info.landscape = exporters::landscape_import(terrain.heights, layout, encoding);
  out.write("manifest.json", exporters::manifest_json(info, out.files()));
  for (const auto& r : qa)
    if (!r.passed()) throw std::runtime_error("QA of " + r.path + " failed; see qa/report.html");
}

}  // namespace worldsmith::pipeline
