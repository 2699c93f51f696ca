// The `build` command as a list of stages. Each stage reads what the stages
// before it made (a Build) and adds its own typed result, its files and its
// part of the manifest; build_world runs the list.
#include "pipeline/build.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <atomic>
#include <chrono>
#include <cstdio>
#include <limits>
#include <map>
#include <utility>

#include "exporters/landscape.h"
#include "exporters/manifest.h"
#include "exporters/preview.h"
#include "exporters/png.h"
#include "exporters/road_files.h"
#include "exporters/viewer_files.h"
#include "exporters/water_files.h"
#include "mesh/error.h"
#include "qa/qa.h"
#include "pipeline/road_network.h"
#include "pipeline/scatter_stage.h"
#include "pipeline/terrain_meshes.h"
#include "terrain/landform.h"
#include "terrain/masks.h"
#include "terrain/terrain.h"
#include "worldsmith_version.h"

namespace worldsmith::pipeline {

namespace {

const std::string kGenerator = std::string("worldsmith ") + WORLDSMITH_VERSION;

// The Landscape as UE will import it: sizes, encoding, optional World Partition tiles.
struct LandscapeResult {
  exporters::LandscapeLayout layout;
  exporters::HeightEncoding encoding;
  std::optional<exporters::LandscapeTiling> tiling;
};

// The terrain LODs' and the roads' files as written, for the stages that stand on them.
struct MeshesResult {
  TerrainMeshOptions options;
  std::string lod0_glb, roads_glb;
};

struct ScatterResult {
  std::vector<exporters::PreviewDot> placed, rejected;
};

}  // namespace

// What the stages have made so far.
struct Build {
  Build(const WorldSpec& s, const BuildOptions& o, Log& l, exporters::OutputDir& d)
      : spec(s), options(o), log(l), out(d) {}
  const WorldSpec& spec;
  const BuildOptions& options;
  Log& log;
  exporters::OutputDir& out;
  exporters::ManifestInfo manifest;
  std::vector<scatter::Asset> assets;                       // loaded (and refused) before the first file
  std::vector<std::array<std::uint8_t, 3>> biotope_colors;  // in spec order, as manifest.biotopes has the names
  terrain::Terrain terrain;
  terrain::CoarseErosion coarse_erosion;
  terrain::SurfaceDrainage drainage;  // of the eroded heights, until the water has read it
  std::vector<terrain::Mask> masks;   // the terrain masks written so far, for the manifest (no values)
  water::Water water;
  RoadNetwork roads;
  LandscapeResult landscape;
  MeshesResult meshes;
  exporters::PreviewMaps preview;  // from the landscape stage, for the previews after the scatter
  ScatterResult scatter;
  std::vector<qa::FileReport> qa;
  std::function<void(double)> progress() const {
    return [this](double f) { log.progress(f); };
  }
};

namespace {

// How the finished terrain reads as a landscape (terrain/landform.h), for the manifest.
nlohmann::json landform_json(const terrain::Landform& f) {
  nlohmann::json bins = nlohmann::json::array();
  for (const auto& b : f.slope_area) bins.push_back({b.log10_area, b.median_slope, b.samples});
  return {{"steeper_than_45_deg", f.steeper_than_45},
          {"steeper_than_60_deg", f.steeper_than_60},
          {"slope_p50", f.slope_p50},
          {"slope_p99", f.slope_p99},
          {"pit_area", f.pit_area},
          {"pit_area_outside_lakes", f.pit_area_outside_lakes},
          {"lake_candidates", f.lake_candidates},
          {"lake_candidate_area", f.lake_candidate_area},
          {"concavity", f.concavity},
          {"concavity_r2", f.concavity_r2},
          {"concavity_from_1e3_m2", f.concavity_from_1e3},
          {"concavity_r2_from_1e3_m2", f.concavity_r2_from_1e3},
          {"slope_area_bins", bins},
          {"border_slope_p99", f.band_slope_p99},
          {"inside_slope_p99", f.inside_slope_p99},
          {"border_max_step_m", f.band_max_step},
          {"inside_max_step_m", f.inside_max_step}};
}

// The Landscape's height encoding and import settings, for the heights as they now are.
void encode_landscape(Build& b) {
  b.landscape.encoding = exporters::height_encoding_for(b.terrain.heights);
  b.manifest.landscape = exporters::landscape_import(b.terrain.heights, b.landscape.layout, b.landscape.encoding);
}

void terrain_stage(Build& b) {
  b.terrain = terrain::generate_terrain(terrain_params(b.spec), b.options.tile_size, b.progress());
  encode_landscape(b);
}

// The erosion's parameters as they ran, for the manifest.
void describe_erosion(Build& b) {
  const terrain::ErosionParams p = erosion_params(b.spec);
  const auto& c = b.coarse_erosion;
  nlohmann::json materials;
  for (std::size_t k = 0; k < p.materials.size(); ++k)
    materials[b.spec.biotopes[k].name] = {{"erodibility", p.materials[k].erodibility},
                                          {"talus_angle_deg", p.materials[k].talus_deg},
                                          {"deposition", p.materials[k].deposition},
                                          {"uplift", p.materials[k].uplift}};
  b.manifest.erosion = {{"steps", p.steps},
                        {"coarse_grid", {c.width, c.height}},
                        {"coarse_cell_m", c.cell},
                        {"stream_power", p.stream_power},
                        {"area_exponent", p.area_exponent},
                        {"deposition", p.deposition},
                        {"diffusion_m2", p.diffusion},
                        {"talus_iterations", p.talus_iterations},
                        {"fine_talus_iterations", p.fine_talus_iterations},
                        {"uplift_m", p.uplift},
                        {"base_uplift_m", p.base_uplift},
                        {"channel_area_m2", p.channel_area},
                        {"fine_halo_samples", terrain::fine_halo(p)},
                        {"materials", materials}};
}

// The world-wide coarse grid (the global job's part).
void erosion_coarse_stage(Build& b) {
  b.coarse_erosion = terrain::erode_coarse(b.terrain.heights, b.terrain.layers, erosion_params(b.spec), b.progress());
  describe_erosion(b);
}

// A mask's PNG, written as soon as what it reads is final, a row at a time: a
// big world's masks are half a gigabyte each. The callers keep its name and
// meaning (Build::masks) for the manifest.
std::string mask_path(const terrain::Mask& m) { return "landscape/masks/" + m.name + ".png"; }
void write_mask(Build& b, const terrain::MaskRows& m, exporters::PngContent content) {
  const int w = b.terrain.heights.width(), h = b.terrain.heights.height();
  std::vector<std::uint16_t> row(static_cast<std::size_t>(w));
  b.out.write(mask_path(m.info), exporters::encode_png_gray16_rows(
                                     w, h,
                                     [&](int y) {
                                       m.row(mesh::grid_row(y, h), row.data());
                                       return row.data();
                                     },
                                     content));
}

// The erosion and deposition masks, then the drainage and its flow mask, once
// the full-resolution pass has run everywhere. The blended heights go before
// the drainage, which is flooded alone: nothing of a big world is held twice.
void finish_erosion(Build& b, mesh::Heightfield blended) {
  const mesh::Heightfield& f = b.terrain.heights;
  {
    const auto depth = terrain::depth_mask_rows(blended, f);
    tbb::parallel_invoke([&] { write_mask(b, depth[0], exporters::PngContent::smooth); },
                         [&] { write_mask(b, depth[1], exporters::PngContent::smooth); });
    blended = {};
    b.drainage = terrain::drain_surface_in_place(b.terrain.heights.data(), f.width(), f.height(), f.spacing());
    const auto flow = terrain::flow_mask_rows(b.drainage.drainage, f.spacing(), f.width(), f.size());
    write_mask(b, flow, exporters::PngContent::levels);
    b.masks = {flow.info, depth[0].info, depth[1].info};
  }
  encode_landscape(b);
}

// Full resolution, tile by tile, each from its blended heights and halo: the
// bits do not depend on the tile size.
void erosion_fine_stage(Build& b) {
  const terrain::ErosionParams params = erosion_params(b.spec);
  mesh::Heightfield blended = b.terrain.heights;
  const auto tiles = mesh::tile_grid(blended.width(), blended.height(), b.options.tile_size);
  std::atomic<int> done{0};
  tbb::parallel_for(std::size_t(0), tiles.size(), [&](std::size_t k) {
    terrain::erode_fine(blended, tiles[k].core, b.terrain.layers, params, b.coarse_erosion, b.terrain.heights);
    b.log.progress(0.9 * ++done / double(tiles.size()));
  });
  finish_erosion(b, std::move(blended));
}

// How the terrain reads as a landscape, before roads cut it.
void landform_stage(Build& b) {
  b.manifest.landform = landform_json(
      terrain::measure_landform(b.terrain.heights, b.terrain.layers, b.spec.erosion ? &b.drainage : nullptr));
  if (!b.spec.water) b.drainage = {};  // the water reads it last
}

// Lakes, rivers and the sea from the drainage (the erosion's, when it ran),
// pits filled and beds carved; their meshes and UE5 water splines.
void water_stage(Build& b) {
  water::WaterParams params = *b.spec.water;
  for (std::size_t k = 0; k < b.spec.biotopes.size(); ++k)  // declared levels, from where each biotope has the majority
    if (const auto level = b.spec.biotopes[k].water_level) {
      auto& d = params.declared.emplace_back();
      d.source = b.spec.source + ": /biotopes/" + std::to_string(k) + "/water_level";
      d.level = *level;
      const auto& weight = b.terrain.layers[k];
      for (std::size_t s = 0; s < weight.size(); ++s)
        if (weight[s] > 127) d.seeds.push_back(std::uint32_t(s));
    }
  b.water = water::build_water(b.terrain.heights, params, std::exchange(b.drainage, {}));
  encode_landscape(b);
  const water::Water& w = b.water;
  const bool draco = b.spec.exports.meshes.draco && !b.options.no_draco;
  const auto glb = exporters::water_glb(w, draco, kGenerator);
  b.out.write("meshes/water.glb", glb.bytes);
  b.manifest.water_mesh = "meshes/water.glb";
  b.out.write("water/water.json", exporters::water_json(w));
  double lake_area = 0, river_length = 0;
  nlohmann::json lakes = nlohmann::json::array();
  for (std::size_t k = 0; k < w.lakes.size(); ++k) {
    const auto& l = w.lakes[k];
    lake_area += l.area;
    lakes.push_back({{"name", (l.sea ? "Sea_" : "Lake_") + std::to_string(k)},
                     {"level_m", l.level},
                     {"area_m2", l.area},
                     {"max_depth_m", l.max_depth}});
  }
  std::map<std::string, int> ends;
  std::size_t rivers = 0;
  for (const auto& r : w.rivers)
    if (r.points.size() >= 2) ++rivers, river_length += r.length, ++ends[water::end_name(r.end)];
  const auto& p = *b.spec.water;
  b.manifest.water = {{"mesh", "meshes/water.glb"},
                      {"splines", "water/water.json"},
                      {"lakes", lakes},
                      {"lake_area_m2", lake_area},
                      {"rivers", rivers},
                      {"river_length_m", river_length},
                      {"river_ends", ends},
                      {"water_mesh_triangles", glb.triangles},
                      {"filled_pits", w.filled_pits},
                      {"filled_volume_m3", w.filled_volume},
                      {"pit_area_outside_water", w.pit_area_outside_water},
                      {"params",
                       {{"lake_min_area_m2", p.lake_min_area},
                        {"lake_min_depth_m", p.lake_min_depth},
                        {"sea_level_m", p.sea_level ? nlohmann::json(*p.sea_level) : nlohmann::json()},
                        {"river_min_area_m2", p.river_min_area},
                        {"runoff_m3_s_per_km2", p.runoff},
                        {"width", {p.width_coefficient, p.width_exponent}},
                        {"depth", {p.depth_coefficient, p.depth_exponent}},
                        {"min_width_m", p.min_width}}}};
}

// Bridges where the roads cross water; and the check that no road deck on
// the ground lies over water (bridges begin before that).
void record_bridges(Build& b) {
  std::size_t wet = 0;
  for (const auto& r : b.roads.roads)
    roads::for_each_deck_sample(r, b.terrain.heights, 0.0, [&](int i, int j) {
      if (b.water.at(std::size_t(j) * std::size_t(b.terrain.heights.width()) + std::size_t(i))) ++wet;
    });
  b.manifest.water["road_deck_samples_over_water"] = wet;
  if (wet > 0) b.manifest.notes.push_back(std::to_string(wet) + " samples of road deck lie over water");
  const mesh::Heightfield& f = b.terrain.heights;
  for (const auto& br : b.roads.bridges) {
    // Along the chord: how far the deck's crown stays above the ground, and
    // the mean downstream direction of the river under it.
    const double dx = br.end[0] - br.start[0], dy = br.end[1] - br.start[1], chord = std::hypot(dx, dy);
    double above = 1e300, fx = 0, fy = 0;
    const int n = std::max(2, int(std::ceil(chord / f.spacing())));
    for (int k = 1; k < n; ++k) {
      const double t = double(k) / n, x = br.start[0] + t * dx, y = br.start[1] + t * dy;
      above = std::min(above, br.start[2] + t * (br.end[2] - br.start[2]) - roads::ground_height(f, x, y));
      if (const auto* w = b.water.at(f.nearest(x, y))) fx += w->flow[0], fy += w->flow[1];
    }
    nlohmann::json skew;  // degrees off square to the river; none over a lake
    if (std::hypot(fx, fy) > 0 && chord > 0)
      skew = std::asin(std::min(1.0, std::abs(fx * dx + fy * dy) / (std::hypot(fx, fy) * chord))) * 180 /
             3.14159265358979323846;
    b.manifest.bridges.push_back({{"name", br.name()},
                                  {"road", br.road},
                                  {"at", {(br.start[0] + br.end[0]) / 2, (br.start[1] + br.end[1]) / 2}},
                                  {"length_m", br.length},
                                  {"water_level_m", br.span.water_level},
                                  {"clearance_m", br.clearance},
                                  {"skew_deg", skew},
                                  {"deck_over_ground_m", above},
                                  {"piers", br.piers},
                                  {"triangles", br.mesh.triangles.size()}});
    if (above < 0)
      b.manifest.notes.push_back(br.name() + ": the ground rises " + std::to_string(-above) + " m through its deck");
  }
}

void roads_stage(Build& b) {
  b.roads = build_road_network(b.spec, b.terrain, b.meshes.options.tile_quads, b.spec.water ? &b.water : nullptr,
                               b.progress());
  if (b.spec.water) record_bridges(b);
}

void landscape_stage(Build& b) {
  const WorldSpec& spec = b.spec;
  if (spec.exports.landscape_tiles) {
    auto& tiling = b.landscape.tiling;
    tiling =
        exporters::landscape_tiling(spec.width, spec.height, *spec.exports.landscape_tiles, "/export/landscape/tiles");
    if (tiling->nx * tiling->tile_width != spec.width || tiling->ny * tiling->tile_height != spec.height)
      b.manifest.notes.push_back("landscape/tiles cover the first " + std::to_string(tiling->nx * tiling->tile_width) +
                                 " x " + std::to_string(tiling->ny * tiling->tile_height) +
                                 " samples (north-west corner) of " + std::to_string(spec.width) + " x " +
                                 std::to_string(spec.height));
  }
  exporters::write_landscape(b.out, b.terrain.heights, b.landscape.encoding, b.manifest.biotopes, b.terrain.layers,
                             b.landscape.tiling, b.progress());
  const int w = spec.width, h = spec.height;
  if (!b.roads.empty())  // a mask of its own, outside the biotope weights
    b.out.write("landscape/layers/road_mask.png",
                exporters::encode_png_gray8_grid(w, h, b.roads.mask, exporters::PngContent::binary));
  if (spec.water) {
    const auto& wm = b.water;
    b.out.write("landscape/masks/water.png",
                exporters::encode_png_gray8_grid(w, h, wm.mask, exporters::PngContent::binary));
    b.manifest.masks.push_back({{"path", "landscape/masks/water.png"},
                                {"meaning", "lakes, the sea and rivers"},
                                {"encoding", "8-bit: 255 water, 0 dry"}});
    // Flow direction for river materials: east in red, north in green, 128
    // still; each image row (north first) made from the wet samples of its grid row.
    std::vector<std::uint8_t> row(std::size_t(w) * 3);
    auto flow_row = [&](int y) -> const std::uint8_t* {
      for (std::size_t k = 0; k < row.size(); k += 3) row[k] = row[k + 1] = 128, row[k + 2] = 0;
      const std::size_t j = std::size_t(mesh::grid_row(y, h)), first = j * std::size_t(w);
      auto e = std::lower_bound(wm.wet.begin(), wm.wet.end(), first,
                                [](const water::Water::Wet& a, std::size_t s) { return a.sample < s; });
      for (; e != wm.wet.end() && e->sample < first + std::size_t(w); ++e) {
        const std::size_t at = 3 * (e->sample - first);
        row[at] = std::uint8_t(std::lround(127.5 + 127.0 * e->flow[0]));
        row[at + 1] = std::uint8_t(std::lround(127.5 + 127.0 * e->flow[1]));
      }
      return row.data();
    };
    b.out.write("landscape/masks/water_flow.png",
                exporters::encode_png_rgb8_rows(w, h, flow_row, exporters::PngContent::levels));
    b.manifest.masks.push_back(
        {{"path", "landscape/masks/water_flow.png"},
         {"meaning", "rivers' downstream direction (world X east, Y north)"},
         {"encoding", "8-bit RGB: R = 127.5 + 127 dx, G = 127.5 + 127 dy (128, 128 where still), B 0"}});
  }
  // The previews' maps while the road mask is here (the instances are drawn
  // over them after the scatter); nothing after this stage reads the mask.
  auto& roads = b.roads.mask;  // with the bridges drawn as road
  for (std::size_t i = 0; i < b.roads.under_bridges.size(); ++i)
    if (b.roads.under_bridges[i]) roads[i] = 255;
  b.preview = exporters::preview_maps(b.terrain.heights, b.biotope_colors, b.terrain.layers,
                                      spec.exports.preview_max_size, roads, b.water.mask);
  std::vector<std::uint8_t>().swap(roads);  // freed (= {} would only clear it)
  if (!spec.erosion) return;
  const auto shape = terrain::shape_mask_rows(b.terrain.heights);
  tbb::parallel_invoke([&] { write_mask(b, shape[0], exporters::PngContent::noisy); },
                       [&] { write_mask(b, shape[1], exporters::PngContent::noisy); });
  for (const auto& m : shape) b.masks.push_back(m.info);
  for (const auto& m : b.masks)
    b.manifest.masks.push_back({{"path", mask_path(m)}, {"meaning", m.meaning}, {"encoding", m.encoding}});
}

void meshes_stage(Build& b) {
  const WorldSpec& spec = b.spec;
  const MeshesSpec& ms = spec.exports.meshes;
  TerrainMeshOptions& o = b.meshes.options;
  for (const auto& l : ms.lods)
    o.lods.push_back(
        {l.max_error, l.max_triangles ? std::optional<std::size_t>(std::size_t(*l.max_triangles)) : std::nullopt});
  if (o.lods.empty()) o.lods = default_lods(b.terrain.heights);
  o.skirt_depth = float(ms.skirt_depth);
  o.draco = ms.draco && !b.options.no_draco;
  if (!b.roads.empty()) o.holes = &b.roads.holes;
  // The biotope colours as the terrain's base colour: power-of-two textures (UE streams and mips
  // only those) of about two samples per texel at LOD0, halving per level, 256 to 2048 texels.
  o.base_color_png = [&](int lod) {
    int side = 256;
    while (side < 2048 && 2 * side <= (std::max(spec.width, spec.height) - 1) >> lod) side *= 2;
    return exporters::encode_png_rgb8(
        side, side, exporters::biotope_color_texture(b.terrain.heights, b.biotope_colors, b.terrain.layers, side));
  };
  const auto lods = build_terrain_meshes(b.terrain.heights, o, kGenerator, b.progress());
  for (std::size_t k = 0; k < lods.size(); ++k) {
    const auto& g = lods[k].glb;
    const std::string path = "meshes/terrain_lod" + std::to_string(k) + ".glb";
    b.out.write(path, g.bytes);
    if (k == 0) b.meshes.lod0_glb = g.bytes;
    b.manifest.meshes.push_back({path, int(k), g.error_bound, g.max_error, g.triangles, g.tiles.size(), g.position_step,
                                 lods[k].request.max_triangles});
  }
  b.manifest.mesh_tile_quads = o.tile_quads;
  b.manifest.mesh_skirt_depth_m = ms.skirt_depth;
  if (b.roads.empty()) return;
  const auto glb = exporters::roads_glb(b.roads.roads, b.terrain.heights, o.draco, kGenerator);
  b.out.write("meshes/roads.glb", glb.bytes);
  b.meshes.roads_glb = glb.bytes;
  b.out.write("roads/roads.json", exporters::roads_json(b.roads.roads, b.roads.bridges));
  b.manifest.roads_mesh = "meshes/roads.glb";
  if (!b.roads.bridges.empty()) {
    const auto bridges = exporters::bridges_glb(b.roads.bridges, b.terrain.heights, o.draco, kGenerator);
    b.out.write("meshes/bridges.glb", bridges.bytes);
    b.manifest.bridges_mesh = "meshes/bridges.glb";
  }
  for (const auto& r : b.roads.roads)
    b.manifest.roads.push_back({r.params.name, r.params.planner, r.length, r.params.width, r.params.max_grade,
                                r.profile_max_grade, r.max_cut, r.max_fill, r.mesh.triangles.size()});
}

void scatter_stage(Build& b) {
  const auto sc = run_scatter(b.spec, std::move(b.assets), b.terrain, b.landscape.encoding, b.manifest.landscape,
                              b.meshes.lod0_glb, b.meshes.roads_glb, b.water.mask, b.roads.under_bridges, b.progress());
  write_scatter_files(b.out, b.spec, sc, b.meshes.options.draco, b.manifest);
  b.scatter = {preview_dots(sc), rejected_dots(sc)};
}

void previews_stage(Build& b) {
  exporters::write_previews(b.out, std::move(b.preview), b.scatter.placed, b.scatter.rejected);
}

// The same checks `worldsmith qa` runs, on the files as written, with every finding an error.
void qa_stage(Build& b) {
  const auto& info = b.manifest;
  std::vector<std::string> paths;
  for (const auto& m : info.meshes) paths.push_back(m.path);
  if (info.roads_mesh) paths.push_back(*info.roads_mesh);
  if (info.instances_mesh) paths.push_back(*info.instances_mesh);
  if (info.water_mesh) paths.push_back(*info.water_mesh);
  if (info.bridges_mesh) paths.push_back(*info.bridges_mesh);
  auto& qa = b.qa;
  qa.resize(paths.size());
  std::vector<std::string> bytes(paths.size());  // each file read once, for its checks and the road seams
  tbb::parallel_for(std::size_t(0), qa.size(),
                    [&](std::size_t k) { bytes[k] = exporters::read_file_bytes(b.out.root() + "/" + paths[k]); });
  tbb::parallel_for(std::size_t(0), qa.size(), [&](std::size_t k) {
    qa::Rules rules = qa::profile("strict").base;
    rules.mesh.require_normals = rules.mesh.require_texcoords = true;
    const bool tile = k < info.meshes.size();
    if (!tile) rules.max_boundary_loops = 1;  // a road mesh: one outline per road
    if (info.instances_mesh && paths[k] == *info.instances_mesh) {
      rules.mesh.require_texcoords = false;                                // the assets carry no textures
      rules.max_boundary_loops = std::numeric_limits<std::size_t>::max();  // grass blades are open cards
    }
    if (info.water_mesh && paths[k] == *info.water_mesh)  // open surfaces: lakes with islands, river ribbons
      rules.max_boundary_loops = std::numeric_limits<std::size_t>::max();
    if (info.bridges_mesh && paths[k] == *info.bridges_mesh) {
      rules.max_boundary_loops = 0;                           // closed solids
      rules.severity["attribute_seams"] = qa::Severity::off;  // hard edges by design, not worth a marker each
    }
    qa[k] = qa::check_file(bytes[k], paths[k], b.out.root(), rules, tile ? &b.terrain.heights : nullptr);
  });
  if (info.roads_mesh) {
    const std::string& road_bytes = bytes[info.meshes.size()];  // roads.glb follows the terrain files
    tbb::parallel_for(std::size_t(0), info.meshes.size(), [&](std::size_t k) {
      qa[k].file_checks.push_back(qa::road_seams(bytes[k], road_bytes, paths[k]));
    });
  }
  b.out.write("qa/report.json", qa::qa_json(qa));
  b.out.write("qa/report.html", qa::qa_html(qa, "../viewer/index.html"));
  for (const auto& r : qa) {
    b.manifest.qa.push_back({r.path, r.passed(), {}});
    for (const auto* c : r.failed()) b.manifest.qa.back().failed_checks.push_back(c->name);
  }
}

// The offline viewer and the files it reads (viewer/pack.js follows the manifest).
void viewer_stage(Build& b) {
  exporters::write_viewer(b.out, b.out.files(), b.spec.exports.viewer == ViewerExport::full);
}

// The manifest's world part: what was asked for and how heights are stored.
void describe_world(Build& b) {
  const WorldSpec& spec = b.spec;
  auto& info = b.manifest;
  info.world_name = spec.name;
  info.spec_sha256 = exporters::sha256_hex(spec.normalised_json);
  for (const auto& f : spec.inputs) info.inputs.push_back({f.path, 0, f.sha256});
  info.width = spec.width;
  info.height = spec.height;
  info.spacing = spec.spacing;
  info.encoding = b.landscape.encoding;
}

bool always(const WorldSpec&) { return true; }
bool with_erosion(const WorldSpec& s) { return s.erosion.has_value(); }
bool with_roads(const WorldSpec& s) { return !s.roads.empty(); }
bool with_water(const WorldSpec& s) { return s.water.has_value(); }
bool with_viewer(const WorldSpec& s) { return s.exports.viewer != ViewerExport::none; }
bool with_species(const WorldSpec& s) { return !s.scatter.species.empty(); }

}  // namespace

const std::vector<BuildStage>& build_stages() {
  static const std::vector<BuildStage> stages = {
      {"terrain", always, terrain_stage, StageScope::tile},
      {"erosion: coarse grid", with_erosion, erosion_coarse_stage, StageScope::global},
      {"erosion: full resolution", with_erosion, erosion_fine_stage, StageScope::tile},
      {"landform", always, landform_stage, StageScope::merge},
      {"water", with_water, water_stage, StageScope::merge},
      {"roads", with_roads, roads_stage, StageScope::merge},
      {"export landscape", always, landscape_stage, StageScope::merge},
      {"meshes", always, meshes_stage, StageScope::merge},
      {"scatter", with_species, scatter_stage, StageScope::merge},
      {"export previews", always, previews_stage, StageScope::merge},
      {"qa", always, qa_stage, StageScope::merge},
      {"viewer", with_viewer, viewer_stage, StageScope::merge},
  };
  return stages;
}

void build_world(const WorldSpec& spec, const BuildOptions& options, Log& log, JobResults* jobs) {
  // Everything that can be refused is refused before the first file is written,
  // the output directory (held from here on) before any work.
  std::vector<scatter::Asset> assets = load_scatter_assets(spec);
  exporters::OutputDir out(options.out_dir, exporters::OutputDir::Build{});
  Build b(spec, options, log, out);
  b.assets = std::move(assets);
  for (const auto& bt : spec.biotopes) b.manifest.biotopes.push_back(bt.name), b.biotope_colors.push_back(bt.color);
  // The Landscape's components and the mesh tiles follow from the size alone; the roads' holes are split on the tiles.
  b.landscape.layout = *exporters::landscape_layout(spec.width, spec.height);
  const auto& l = b.landscape.layout;
  b.meshes.options.tile_quads =
      spec.exports.meshes.tile_quads.value_or(default_tile_quads(l.quads_per_section * l.sections_per_component));
  if (jobs) {  // the merge: the stages before it ran in the jobs
    b.terrain = std::move(jobs->terrain);
    b.coarse_erosion = std::move(jobs->coarse_erosion);
    encode_landscape(b);
    b.manifest.stages = jobs->stages;
    if (spec.erosion) {  // the fine stage's world-wide end: depths and drainage, counted in with it
      log.stage_begin("erosion: depths and drainage");
      const auto t0 = std::chrono::steady_clock::now();
      describe_erosion(b);
      finish_erosion(b, std::exchange(jobs->blended, {}));  // not held for the stages after it
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      log.stage_end(seconds);
      for (auto& s : b.manifest.stages)
        if (s.name == "erosion: full resolution") s.seconds += seconds;
    }
  }
  for (const BuildStage& stage : build_stages()) {
    if (!stage.runs(spec) || (jobs && stage.scope != StageScope::merge)) continue;
    log.stage_begin(stage.name);
    const auto t0 = std::chrono::steady_clock::now();
    try {
      stage.run(b);
    } catch (const InputError&) {  // found only now (a road that cannot be built): no partial output
      out.discard();
      throw;
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    log.stage_end(seconds);
    b.manifest.stages.push_back({stage.name, seconds});
#ifdef __GLIBC__
    // What the stage freed goes back to the system: glibc keeps the smaller
    // blocks (under 32 MB) of every thread's heap (the default world's peak:
    // 304 MiB with this, 356 without).
    malloc_trim(0);
#endif
  }
  describe_world(b);
  const std::string manifest = exporters::manifest_json(b.manifest, out.files());
  out.write("manifest.json", manifest);
  if (spec.exports.viewer != ViewerExport::none)
    out.write("viewer/pack.js",
              exporters::viewer_pack_js(manifest, exporters::read_file_bytes(out.root() + "/qa/report.json")));
  for (const auto& stale : out.remove_stale()) log.info("removed " + stale + ", left by an earlier build");
  for (const auto& r : b.qa)
    if (!r.passed()) throw std::runtime_error("QA of " + r.path + " failed; see qa/report.html");
}

}  // namespace worldsmith::pipeline
