#include "pipeline/build.h"

#include <chrono>

#include "exporters/landscape.h"
#include "exporters/manifest.h"
#include "exporters/preview.h"
#include "pipeline/terrain.h"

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

  info.world_name = spec.name;
  info.spec_sha256 = exporters::sha256_hex(
      std::span(reinterpret_cast<const std::uint8_t*>(spec.normalised_json.data()), spec.normalised_json.size()));
  for (const auto& f : spec.inputs) info.inputs.push_back({f.path, 0, f.sha256});
  info.biotopes = names;
  info.width = spec.width;
  info.height = spec.height;
  info.spacing = spec.spacing;
  info.encoding = encoding;
  info.landscape = exporters::landscape_import(terrain.heights, *exporters::landscape_layout(spec.width, spec.height), encoding);
  out.write("manifest.json", exporters::manifest_json(info, out.files()));
}

}  // namespace worldsmith::pipeline
