#include "pipeline/scatter_stage.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "exporters/gltf.h"
#include "exporters/instance_files.h"
#include "worldsmith_version.h"
#include "mesh/bilinear.h"
#include "mesh/distance.h"
#include "mesh/error.h"
#include "mesh/seed.h"

namespace worldsmith::pipeline {

namespace {

std::array<double, 3> transform(const std::array<double, 16>& m, const float* p) {
  std::array<double, 3> g{};
  for (int r = 0; r < 3; ++r)
    g[std::size_t(r)] =
        m[std::size_t(r)] * p[0] + m[std::size_t(4 + r)] * p[1] + m[std::size_t(8 + r)] * p[2] + m[std::size_t(12 + r)];
  return exporters::from_gltf(g);
}

// UE's names for collision meshes inside an asset file (UCX_ convex, UBX_ box,
// USP_ sphere, UCP_ capsule): they collide and are not drawn.
bool is_collision_node(const std::string& name) {
  for (const char* prefix : {"UCX_", "UBX_", "USP_", "UCP_"})
    if (name.rfind(prefix, 0) == 0) return true;
  return false;
}

// Every triangle of a glTF's default scene, in world axes (asset files' own
// frame): the drawn ones into render, those of UE collision nodes into collision.
scatter::Asset asset_file(const std::string& path, const std::string& field) {
  std::vector<exporters::ReadPrimitive> prims;
  try {
    prims = exporters::read_gltf_file(path);
  } catch (const InputError& e) {
    throw InputError(field + ": " + e.what());
  }
  scatter::Asset a;
  for (const auto& p : prims) {
    if (!p.defects.empty()) throw InputError(field + ": " + path + ": " + p.name + ": " + p.defects.front());
    if (p.mode != 4)
      throw InputError(field + ": " + path + ": " + p.name + ": only triangle primitives can be scattered (mode " +
                       std::to_string(p.mode) + ")");
    scatter::AssetMesh& m = is_collision_node(p.name) ? a.collision : a.render;
    const auto base = std::uint32_t(m.positions.size());
    const std::size_t n = p.data.vertex_count();
    for (std::size_t k = 0; k < n; ++k) {
      const auto w = transform(p.to_world, p.data.positions.data() + 3 * k);
      if (!std::isfinite(w[0]) || !std::isfinite(w[1]) || !std::isfinite(w[2]))
        throw InputError(field + ": " + path + ": " + p.name + ": a vertex is not finite");
      m.positions.push_back({float(w[0]), float(w[1]), float(w[2])});
    }
    for (std::size_t t = 0; t + 2 < p.data.indices.size(); t += 3) {
      const std::array<std::uint32_t, 3> tri{p.data.indices[t] + base, p.data.indices[t + 1] + base,
                                             p.data.indices[t + 2] + base};
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
      m.triangles.push_back(tri);
    }
  }
  if (a.render.triangles.empty()) throw InputError(field + ": " + path + ": has no triangles to draw");
  if (a.collision.triangles.empty()) a.collision = a.render;
  for (const auto* m : {&a.render, &a.collision})
    if (m->radius() > 1000.0)
      throw InputError(field + ": " + path + ": reaches " + std::to_string(m->radius()) +
                       " m from its origin; an asset's origin is its base (metres, +Y up)");
  return a;
}

scatter::Asset load_asset(const SpeciesSpec& s, std::size_t k, const std::string& source) {
  const std::string at = source + ": /scatter/species/" + std::to_string(k);
  auto from = [&](const std::string& name, const std::string& path, const std::string& field) -> scatter::Asset {
    if (name.rfind("builtin:", 0) == 0) {
      auto a = scatter::builtin_asset(name.substr(8));
      if (!a) throw InputError(field + ": unknown built-in asset \"" + name + "\"");
      return *a;
    }
    scatter::Asset a = asset_file(path, field);
    a.name = name;
    return a;
  };
  scatter::Asset a = from(s.asset, s.asset_path, at + "/asset");
  // A separate collision file: its collision nodes if it has any, else all it draws.
  if (!s.collision.empty()) a.collision = from(s.collision, s.collision_path, at + "/collision").collision;
  return a;
}

// The density factor of one species at samples i0 .. i1 - 1 of row j: its
// biotopes' blended weights, times the noise and the mask.
void density_row(const WorldSpec& spec, const SpeciesSpec& s, const terrain::Terrain& t, int j, int i0, int i1,
                 float* row) {
  const int w = spec.width, h = spec.height;
  const auto n = std::size_t(i1 - i0);
  const auto& f = t.heights;
  std::fill(row, row + n, 0.0f);
  const std::size_t first = std::size_t(j) * std::size_t(w) + std::size_t(i0);
  for (const auto& [b, factor] : s.biotopes) {
    const std::uint8_t* layer = t.layers[std::size_t(b)].data() + first;
    for (std::size_t k = 0; k < n; ++k) row[k] += float(factor) * float(layer[k]) * (1.0f / 255.0f);
  }
  if (s.density_noise) {
    std::vector<float> xs(n), ys(n, float(f.y_of(j))), noise(n, 0.0f);
    for (std::size_t k = 0; k < n; ++k) xs[k] = float(f.x_of(i0 + int(k)));
    terrain::add_noise_layer(*s.density_noise, xs.data(), ys.data(), n, noise.data());
    for (std::size_t k = 0; k < n; ++k) row[k] *= std::clamp(0.5f + noise[k], 0.0f, 1.0f);
  }
  if (const mesh::Image16& m = s.density_mask_raster; m.width > 0) {  // stretched over the world, north row first
    const double v = (h > 1 ? double(mesh::grid_row(j, h)) / double(h - 1) : 0.0) * double(m.height - 1);
    auto at = [&](int c, int r) { return m.at(c, r); };
    for (std::size_t k = 0; k < n; ++k) {
      const double u = (w > 1 ? double(i0 + int(k)) / double(w - 1) : 0.0) * double(m.width - 1);
      row[k] *= float(mesh::bilinear(at, u, v, m.width, m.height) / 65535.0);
    }
  }
  for (std::size_t k = 0; k < n; ++k) row[k] = std::min(row[k], 1.0f);
}

}  // namespace

scatter::TriangleSoup ground_triangles(std::string_view glb, const std::string& name) {
  scatter::TriangleSoup soup;
  for (const auto& p : exporters::read_gltf(glb, name, "")) {
    if (!p.defects.empty()) throw std::runtime_error(name + ": " + p.defects.front());
    const auto base = std::uint32_t(soup.positions.size());
    for (std::size_t k = 0; k < p.data.vertex_count(); ++k)
      soup.positions.push_back(transform(p.to_world, p.data.positions.data() + 3 * k));
    for (std::size_t t = 0; t + 2 < p.data.indices.size(); t += 3) {
      const auto &a = soup.positions[base + p.data.indices[t]], &b = soup.positions[base + p.data.indices[t + 1]],
                 &c = soup.positions[base + p.data.indices[t + 2]];
      const double nz = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
      if (std::abs(nz) < 1e-12) continue;  // a skirt or a sliver on edge: nothing stands on it
      soup.triangles.push_back({base + p.data.indices[t], base + p.data.indices[t + 1], base + p.data.indices[t + 2]});
    }
  }
  return soup;
}

std::vector<scatter::Asset> load_scatter_assets(const WorldSpec& spec) {
  const auto& all = spec.scatter.species;
  std::vector<scatter::Asset> assets;
  const double area = double(spec.width - 1) * double(spec.height - 1) * spec.spacing * spec.spacing;
  std::vector<double> per_m2, reach;  // candidates per m^2 at most, collision reach of an instance (m)
  for (std::size_t k = 0; k < all.size(); ++k) {
    const SpeciesSpec& s = all[k];
    assets.push_back(load_asset(s, k, spec.source));
    per_m2.push_back(std::min(s.count ? 2.0 * double(*s.count) / area : s.density / 10000.0,
                              scatter::max_candidates_per_m2(s.rules.spacing)));
    reach.push_back(s.rules.collide ? assets.back().collision.radius() * s.rules.scale.max : 0.0);
  }
  // Refuse, before any work, what would not fit in memory or would take hours:
  // too many candidates, or too many neighbours within reach of each.
  for (std::size_t k = 0; k < all.size(); ++k) {
    const SpeciesSpec& s = all[k];
    const std::string at = spec.source + ": /scatter/species/" + std::to_string(k) + " (\"" + s.name + "\"): ";
    const std::string what = s.count ? "count" : "density";
    if (per_m2[k] * area > 2.0e8)
      throw InputError(at + "would make " + std::to_string(std::int64_t(per_m2[k] * area)) +
                       " candidates in this world, more than 200 million; lower its " + what);
    // Its own choice keeps, per candidate, the list of earlier neighbours within reach.
    const double own = std::max(s.rules.spacing, 2.0 * reach[k]);
    const double n_own = per_m2[k] * 3.14159265358979 * own * own;
    if (n_own > 2000.0)
      throw InputError(at + "each candidate would have about " + std::to_string(std::int64_t(n_own)) +
                       " neighbours within " + std::to_string(own) +
                       " m (twice its collision radius at the largest scale); lower its " + what + " or its scale");
    // Against species placed before it, each candidate visits their instances within reach.
    for (std::size_t t = 0; t < all.size(); ++t) {
      const bool before =
          all[t].rules.priority > s.rules.priority || (all[t].rules.priority == s.rules.priority && t < k);
      if (!before) continue;
      const double r = std::max(
          {all[t].rules.priority_radius, all[t].rules.spacing_others, s.rules.spacing_others, reach[t] + reach[k]});
      const double placed =
          std::min(per_m2[t], 1.16 / (all[t].rules.spacing * all[t].rules.spacing));  // hexagonal packing at most
      const double work = per_m2[k] * area * placed * 3.14159265358979 * r * r;
      if (work > 5.0e9)
        throw InputError(at + "would test about " + std::to_string(std::int64_t(work)) + " pairs with \"" +
                         all[t].name + "\" within " + std::to_string(r) +
                         " m (priority_radius, spacing_others or collision radii); lower the " +
                         "densities or that distance");
    }
  }
  return assets;
}

ScatterOutput run_scatter(const WorldSpec& spec, std::vector<scatter::Asset> assets, const terrain::Terrain& terrain,
                          const exporters::HeightEncoding& encoding, const exporters::LandscapeImport& import,
                          std::string_view lod0_glb, std::string_view roads_glb,
                          const std::vector<std::uint8_t>& water_mask, const std::vector<std::uint8_t>& bridges_mask,
                          const std::function<void(double)>& progress) {
  ScatterOutput out;
  const int w = terrain.heights.width(), ht = terrain.heights.height();
  out.assets = std::move(assets);
  scatter::ScatterInput in;
  in.assets = out.assets;
  in.heights = &terrain.heights;
  in.keep_rejected = spec.scatter.write_rejected;
  for (std::size_t k = 0; k < spec.scatter.species.size(); ++k) {
    const SpeciesSpec& s = spec.scatter.species[k];
    out.names.push_back(s.name);
    scatter::SpeciesRules r = s.rules;
    r.name = s.name;
    r.asset = int(k);
    r.density = s.density / 10000.0;  // per hectare -> per m^2
    r.count = s.count ? *s.count : -1;
    // The name joins the seed, so species that share a seed (the default 0) do not share positions.
    r.seed = std::uint64_t(s.seed) ^ mesh::fnv1a64(s.name);
    in.species.push_back(r);
  }
  // Each species' density, with what the world rules out zeroed, made where
  // the scatter asks. For a species with a water distance, how far water is
  // is held beside the world's arrays: a byte a sample (three while made).
  in.density = [&](std::size_t k) -> scatter::DensityRow {
    const SpeciesSpec& s = spec.scatter.species[k];
    const scatter::Interval& near = s.water_distance;
    std::shared_ptr<const std::vector<std::uint8_t>> by_water;
    if (!water_mask.empty() && (near.min > 0 || near.max < 1e300))
      by_water = std::make_shared<const std::vector<std::uint8_t>>(
          mesh::within_distance(water_mask, w, ht, terrain.heights.spacing(), near.min, near.max));
    return [&spec, &s, &terrain, &water_mask, &bridges_mask, by_water, w, ht](int j, int i0, int i1, float* out) {
      density_row(spec, s, terrain, j, i0, i1, out);
      const auto at = [w](int i, int y) { return std::size_t(y) * std::size_t(w) + std::size_t(i); };
      for (int i = i0; i < i1; ++i) {
        float& v = out[i - i0];
        // Dry ground: no sample of water within one sample (the density is bilinear between samples).
        for (int y = std::max(0, j - 1); y <= std::min(ht - 1, j + 1) && !water_mask.empty(); ++y)
          for (int x = std::max(0, i - 1); x <= std::min(w - 1, i + 1); ++x)
            if (water_mask[at(x, y)]) v = 0.0f;
        if (!bridges_mask.empty() && bridges_mask[at(i, j)]) v = 0.0f;  // nothing grows under a bridge
        if (by_water && !(*by_water)[at(i, j)]) v = 0.0f;
      }
    };
  };
  const auto t0 = std::chrono::steady_clock::now();
  const scatter::GroundScene ground(ground_triangles(lod0_glb, "terrain LOD0"),
                                    roads_glb.empty() ? scatter::TriangleSoup{} : ground_triangles(roads_glb, "roads"),
                                    {terrain.heights.origin_x(), terrain.heights.origin_y()});
  out.ground_build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.ground_triangles = ground.triangles();
  in.ground = &ground;
  out.result = scatter::scatter(in, progress);
  const auto& instances = out.result.instances;
  // The Landscape as UE draws it, made once the species' maps are gone.
  const exporters::LandscapeSurface landscape(terrain.heights, encoding, import);
  out.ue_z.resize(instances.size());
  tbb::parallel_for(std::size_t(0), instances.size(), [&](std::size_t k) {
    const auto& p = instances[k].position;
    double z = landscape.z(p[0], p[1]);
    if (const auto hit = ground.cast_down(p[0], p[1]); hit && hit->road) z = std::max(z, p[2]);
    out.ue_z[k] = z;
  });
  return out;
}

void write_scatter_files(exporters::OutputDir& out, const WorldSpec& spec, const ScatterOutput& sc, bool draco,
                         exporters::ManifestInfo& info) {
  using nlohmann::json;
  const auto& r = sc.result;
  std::vector<std::string> asset_names;
  for (const auto& a : sc.assets) asset_names.push_back(a.name);
  // The UE tables stand on what UE draws (the Landscape); the glTF scene on the meshes.
  std::vector<scatter::Instance> on_landscape = r.instances;
  std::vector<double> mesh_z(r.instances.size());
  for (std::size_t k = 0; k < on_landscape.size(); ++k)
    mesh_z[k] = r.instances[k].position[2], on_landscape[k].position[2] = sc.ue_z[k];
  out.write("scatter/instances.csv", exporters::instances_csv(on_landscape, sc.names, asset_names));
  out.write("scatter/instances_datatable.csv", exporters::instances_datatable_csv(on_landscape, sc.names, asset_names));
  out.write("scatter/instances.json", exporters::instances_json(on_landscape, sc.names, asset_names, mesh_z));
  if (spec.scatter.write_rejected) out.write("scatter/rejected.csv", exporters::rejected_csv(r.rejected, sc.names));
  json files = {{"csv", "scatter/instances.csv"},
                {"datatable_csv", "scatter/instances_datatable.csv"},
                {"json", "scatter/instances.json"}};
  if (!r.instances.empty()) {
    const auto glb = exporters::instances_glb(r.instances, sc.names, sc.assets, draco,
                                              std::string("worldsmith ") + WORLDSMITH_VERSION);
    out.write("scatter/instances.glb", glb.bytes);
    info.instances_mesh = "scatter/instances.glb";
    files["glb"] = "scatter/instances.glb";
  }
  if (spec.scatter.write_rejected) files["rejected_csv"] = "scatter/rejected.csv";
  json species = json::array();
  for (std::size_t k = 0; k < sc.names.size(); ++k) {
    const auto& st = r.stats[k];
    json rejected = json::object();
    for (int reason = 0; reason < scatter::kReasons; ++reason)
      rejected[scatter::reason_name(scatter::Reason(reason))] = st.rejected[std::size_t(reason)];
    species.push_back({{"name", sc.names[k]},
                       {"asset", asset_names[k]},
                       {"priority", spec.scatter.species[k].rules.priority},
                       {"candidates", st.candidates},
                       {"placed", st.placed},
                       {"rejected", rejected},
                       {"ground_rays", st.ground_rays},
                       {"collision_rays", st.collision_rays},
                       {"rounds", st.rounds},
                       {"seconds", st.seconds},
                       {"phase_seconds",
                        {{"candidates", st.phase_seconds[0]},
                         {"ground", st.phase_seconds[1]},
                         {"rules", st.phase_seconds[2]},
                         {"choice", st.phase_seconds[3]},
                         {"keep", st.phase_seconds[4]}}}});
  }
  info.scatter = {{"files", files},
                  {"instances", r.instances.size()},
                  {"species", species},
                  {"ground_triangles", sc.ground_triangles},
                  {"ground_build_seconds", sc.ground_build_seconds},
                  {"ground_rays", r.ground_rays},
                  {"ground_rays_per_second", r.ground_seconds > 0.0 ? double(r.ground_rays) / r.ground_seconds : 0.0},
                  {"collision_rays", r.collision_rays},
                  // Instances are absolute: UE centimetres in the Landscape's frame (see ue5.landscape).
                  {"ue5", {{"units", "cm"}, {"axes", "X east, Y south, Z up"}}},
                  {"ground",
                   {{"csv", "landscape"},
                    {"datatable_csv", "landscape"},
                    {"json", "landscape (location_cm); meshes (mesh_z_cm)"},
                    {"glb", "meshes"}}}};
}

std::vector<exporters::PreviewDot> preview_dots(const ScatterOutput& sc) {
  std::vector<double> footprint(sc.assets.size());
  std::vector<std::array<std::uint8_t, 3>> rgb(sc.assets.size());
  for (std::size_t k = 0; k < sc.assets.size(); ++k) {
    const auto b = sc.assets[k].render.bounds();
    footprint[k] = 0.5 * std::max(b[1][0] - b[0][0], b[1][1] - b[0][1]);
    for (int c = 0; c < 3; ++c)  // linear colour to sRGB, brightened so dark foliage shows on the hillshade
      rgb[k][std::size_t(c)] = std::uint8_t(std::clamp(
          std::lround(255.0 * std::pow(std::min(1.0, 1.6 * sc.assets[k].color[std::size_t(c)]), 1.0 / 2.2)), 0L, 255L));
  }
  std::vector<std::size_t> order(sc.assets.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return footprint[a] < footprint[b]; });
  std::vector<exporters::PreviewDot> dots;
  dots.reserve(sc.result.instances.size());
  for (const std::size_t s : order)
    for (const auto& i : sc.result.instances)
      if (std::size_t(i.species) == s) dots.push_back({i.position[0], i.position[1], footprint[s] * i.scale, rgb[s]});
  return dots;
}

std::vector<exporters::PreviewDot> rejected_dots(const ScatterOutput& sc) {
  // slope, altitude, relative_height, road, spacing, priority, collision, count, no_ground
  static constexpr std::array<std::array<std::uint8_t, 3>, scatter::kReasons> colour = {{{255, 140, 0},
                                                                                         {150, 60, 200},
                                                                                         {0, 200, 220},
                                                                                         {230, 20, 20},
                                                                                         {255, 230, 0},
                                                                                         {255, 0, 200},
                                                                                         {255, 255, 255},
                                                                                         {120, 120, 120},
                                                                                         {0, 0, 0}}};
  std::vector<exporters::PreviewDot> dots;
  dots.reserve(sc.result.rejected.size());
  for (const auto& r : sc.result.rejected)
    dots.push_back({r.position[0], r.position[1], 0.0, colour[std::size_t(r.reason)]});
  return dots;
}

}  // namespace worldsmith::pipeline
