#include "pipeline/build.h"

#include <tbb/parallel_for.h>

#include <chrono>
#include <limits>

#include "exporters/landscape.h"
#include "exporters/manifest.h"
#include "exporters/preview.h"
#include "exporters/png.h"
#include "exporters/road_files.h"
#include "qa/qa.h"
#include "pipeline/road_network.h"
#include "pipeline/scatter_stage.h"
#include "terrain/terrain.h"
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

  // Everything that can be refused is refused before the first file is written,
  // the output directory (held from here on) before any work.
  std::vector<scatter::Asset> assets = load_scatter_assets(spec);
  exporters::OutputDir out(options.out_dir, exporters::OutputDir::Build{});
  terrain::Terrain terrain;
  timed("terrain", [&] { terrain = terrain::generate_terrain(terrain_params(spec), options.tile_size, [&](double f) { log.progress(f); }); });

  const auto layout = *exporters::landscape_layout(spec.width, spec.height);
  const MeshesSpec& ms = spec.exports.meshes;
  TerrainMeshOptions mesh_options;
  mesh_options.tile_quads = ms.tile_quads.value_or(default_tile_quads(layout.quads_per_section * layout.sections_per_component));
  RoadNetwork net;
  if (!spec.roads.empty())
    timed("roads", [&] { net = build_road_network(spec, terrain, mesh_options.tile_quads, [&](double f) { log.progress(f); }); });

  std::vector<std::string> names;
  std::vector<std::array<std::uint8_t, 3>> colors;
  for (const auto& b : spec.biotopes) names.push_back(b.name), colors.push_back(b.color);
  const auto encoding = exporters::height_encoding_for(terrain.heights);
  info.landscape = exporters::landscape_import(terrain.heights, layout, encoding);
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
    if (!net.empty()) {  // a mask of its own, outside the biotope weights (north row first, like them)
      const int w = spec.width, h = spec.height;
      std::vector<std::uint8_t> image(net.mask.size());
      for (int r = 0; r < h; ++r)
        std::copy_n(net.mask.data() + std::size_t(h - 1 - r) * std::size_t(w), w, image.data() + std::size_t(r) * std::size_t(w));
      out.write("landscape/layers/road_mask.png", exporters::encode_png_gray8(w, h, image));
    }
  });

  for (const auto& l : ms.lods)
    mesh_options.lods.push_back({l.max_error, l.max_triangles ? std::optional<std::size_t>(std::size_t(*l.max_triangles)) : std::nullopt});
  if (mesh_options.lods.empty()) mesh_options.lods = default_lods(terrain.heights);
  mesh_options.skirt_depth = float(ms.skirt_depth);
  mesh_options.draco = ms.draco && !options.no_draco;
  if (!net.empty()) mesh_options.holes = &net.holes;
  // The biotope colours as the terrain's base colour: power-of-two textures (UE streams and mips
  // only those) of about two samples per texel at LOD0, halving per level, 256 to 2048 texels.
  mesh_options.base_color_png = [&](int lod) {
    int side = 256;
    while (side < 2048 && 2 * side <= (std::max(spec.width, spec.height) - 1) >> lod) side *= 2;
    const auto rgb = exporters::biotope_color_texture(terrain.heights, colors, terrain.layers, side);
    return exporters::encode_png_rgb8(side, side, rgb);
  };
  std::string lod0_bytes, roads_bytes;  // what scatter stands on
  timed("meshes", [&] {
    const auto lods = build_terrain_meshes(terrain.heights, mesh_options, std::string("worldsmith ") + WORLDSMITH_VERSION,
                                           [&](double f) { log.progress(f); });
    for (std::size_t k = 0; k < lods.size(); ++k) {
      const auto& g = lods[k].glb;
      const std::string path = "meshes/terrain_lod" + std::to_string(k) + ".glb";
      out.write(path, std::span(reinterpret_cast<const std::uint8_t*>(g.bytes.data()), g.bytes.size()));
      if (k == 0) lod0_bytes = g.bytes;
      info.meshes.push_back({path, int(k), g.error_bound, g.max_error, g.triangles, g.tiles.size(), g.position_step,
                             lods[k].request.max_triangles});
    }
    if (!net.empty()) {
      const auto glb = exporters::roads_glb(net.roads, terrain.heights, mesh_options.draco, std::string("worldsmith ") + WORLDSMITH_VERSION);
      out.write("meshes/roads.glb", std::span(reinterpret_cast<const std::uint8_t*>(glb.bytes.data()), glb.bytes.size()));
      roads_bytes = glb.bytes;
      out.write("roads/roads.json", exporters::roads_json(net.roads));
      info.roads_mesh = "meshes/roads.glb";
      for (const auto& r : net.roads)
        info.roads.push_back({r.params.name, r.params.planner, r.length, r.params.width, r.params.max_grade, r.profile_max_grade,
                              r.max_cut, r.max_fill, r.mesh.triangles.size()});
    }
  });
  std::vector<exporters::PreviewDot> dots, culled;
  if (!spec.scatter.species.empty())
    timed("scatter", [&] {
      const exporters::LandscapeSurface landscape(terrain.heights, encoding, info.landscape);
      const auto sc = run_scatter(spec, std::move(assets), terrain, landscape, lod0_bytes, roads_bytes, [&](double f) { log.progress(f); });
      write_scatter_files(out, spec, sc, mesh_options.draco, info);
      dots = preview_dots(sc);
      culled = rejected_dots(sc);
    });
  timed("export previews", [&] {
    exporters::write_previews(out, terrain.heights, colors, terrain.layers, spec.exports.preview_max_size, net.mask, dots, culled);
  });

  // The same checks `worldsmith qa` runs, on the files as written, with every finding an error.
  std::vector<qa::FileReport> qa;
  timed("qa", [&] {
    std::vector<std::string> paths;
    for (const auto& m : info.meshes) paths.push_back(m.path);
    if (info.roads_mesh) paths.push_back(*info.roads_mesh);
    if (info.instances_mesh) paths.push_back(*info.instances_mesh);
    qa.resize(paths.size());
    std::vector<std::string> bytes(paths.size());  // each file read once, for its checks and the road seams
    tbb::parallel_for(std::size_t(0), qa.size(), [&](std::size_t k) { bytes[k] = exporters::read_file_bytes(out.root() + "/" + paths[k]); });
    tbb::parallel_for(std::size_t(0), qa.size(), [&](std::size_t k) {
      qa::Rules rules = qa::profile("strict").base;
      rules.mesh.require_normals = rules.mesh.require_texcoords = true;
      const bool tile = k < info.meshes.size();
      if (!tile) rules.max_boundary_loops = 1;  // a road mesh: one outline per road
      if (info.instances_mesh && paths[k] == *info.instances_mesh) {
        rules.mesh.require_texcoords = false;  // the assets carry no textures
        rules.max_boundary_loops = std::numeric_limits<std::size_t>::max();  // grass blades are open cards
      }
      qa[k] = qa::check_file(bytes[k], paths[k], out.root(), rules, tile ? &terrain.heights : nullptr);
    });
    if (info.roads_mesh) {
      const std::string& road_bytes = bytes[info.meshes.size()];  // roads.glb follows the terrain files
      tbb::parallel_for(std::size_t(0), info.meshes.size(),
                        [&](std::size_t k) { qa[k].file_checks.push_back(qa::road_seams(bytes[k], road_bytes, paths[k])); });
    }
    out.write("qa/report.json", qa::qa_json(qa));
    out.write("qa/report.html", qa::qa_html(qa));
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
  out.write("manifest.json", exporters::manifest_json(info, out.files()));
  for (const auto& stale : out.remove_stale()) log.info("removed " + stale + ", left by an earlier build");
  for (const auto& r : qa)
    if (!r.passed()) throw std::runtime_error("QA of " + r.path + " failed; see qa/report.html");
}

}  // namespace worldsmith::pipeline
