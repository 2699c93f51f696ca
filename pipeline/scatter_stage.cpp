#include "pipeline/scatter_stage.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "exporters/gltf.h"
#include "mesh/error.h"

namespace worldsmith::pipeline {

namespace {

std::array<double, 3> transform(const std::array<double, 16>& m, const float* p) {
  std::array<double, 3> g{};
  for (int r = 0; r < 3; ++r) g[std::size_t(r)] = m[std::size_t(r)] * p[0] + m[std::size_t(4 + r)] * p[1] + m[std::size_t(8 + r)] * p[2] + m[std::size_t(12 + r)];
  return exporters::from_gltf(g);
}

// Every triangle of a glTF's default scene, in world axes (asset files' own frame).
scatter::AssetMesh asset_mesh(const std::string& path, const std::string& field) {
  std::vector<exporters::ReadPrimitive> prims;
  try {
    prims = exporters::read_gltf_file(path);
  } catch (const InputError& e) {
    throw InputError(field + ": " + e.what());
  }
  scatter::AssetMesh m;
  for (const auto& p : prims) {
    if (!p.defects.empty()) throw InputError(field + ": " + path + ": " + p.name + ": " + p.defects.front());
    if (p.mode != 4) throw InputError(field + ": " + path + ": " + p.name + ": only triangle primitives can be scattered (mode " + std::to_string(p.mode) + ")");
    const auto base = std::uint32_t(m.positions.size());
    const std::size_t n = p.data.vertex_count();
    for (std::size_t k = 0; k < n; ++k) {
      const auto w = transform(p.to_world, p.data.positions.data() + 3 * k);
      if (!std::isfinite(w[0]) || !std::isfinite(w[1]) || !std::isfinite(w[2]))
        throw InputError(field + ": " + path + ": " + p.name + ": a vertex is not finite");
      m.positions.push_back({float(w[0]), float(w[1]), float(w[2])});
    }
    for (std::size_t t = 0; t + 2 < p.data.indices.size(); t += 3) {
      const std::array<std::uint32_t, 3> tri{p.data.indices[t] + base, p.data.indices[t + 1] + base, p.data.indices[t + 2] + base};
      if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
      m.triangles.push_back(tri);
    }
  }
  if (m.triangles.empty()) throw InputError(field + ": " + path + ": has no triangles");
  if (m.radius() > 1000.0)
    throw InputError(field + ": " + path + ": reaches " + std::to_string(m.radius()) + " m from its origin; an asset's origin is its base (metres, +Y up)");
  return m;
}

scatter::Asset load_asset(const SpeciesSpec& s, std::size_t k) {
  const std::string at = "/scatter/species/" + std::to_string(k);
  auto from = [&](const std::string& name, const std::string& path, const std::string& field) -> scatter::Asset {
    if (name.rfind("builtin:", 0) == 0) {
      auto a = scatter::builtin_asset(name.substr(8));
      if (!a) throw InputError(field + ": unknown built-in asset \"" + name + "\"");
      return *a;
    }
    scatter::Asset a;
    a.name = name;
    a.render = asset_mesh(path, field);
    a.collision = a.render;
    return a;
  };
  scatter::Asset a = from(s.asset, s.asset_path, at + "/asset");
  if (!s.collision.empty()) a.collision = from(s.collision, s.collision_path, at + "/collision").collision;
  return a;
}

// The density factor of one species per sample: its biotopes' blended weights,
// times the noise and the mask.
std::vector<float> density_map(const WorldSpec& spec, const SpeciesSpec& s, const Terrain& t) {
  const int w = spec.width, h = spec.height;
  std::vector<float> map(std::size_t(w) * std::size_t(h), 0.0f);
  const auto& f = t.heights;
  tbb::parallel_for(0, h, [&](int j) {
    float* row = map.data() + std::size_t(j) * std::size_t(w);
    for (const auto& [b, factor] : s.biotopes) {
      const std::uint8_t* layer = t.layers[std::size_t(b)].data() + std::size_t(j) * std::size_t(w);
      for (int i = 0; i < w; ++i) row[i] += float(factor) * float(layer[i]) * (1.0f / 255.0f);
    }
    if (s.density_noise) {
      std::vector<float> xs(std::size_t(w), 0.0f), ys(std::size_t(w), float(f.y_of(j))), n(std::size_t(w), 0.0f);
      for (int i = 0; i < w; ++i) xs[std::size_t(i)] = float(f.x_of(i));
      add_noise_layer(*s.density_noise, xs.data(), ys.data(), std::size_t(w), n.data());
      for (int i = 0; i < w; ++i) row[i] *= std::clamp(0.5f + n[std::size_t(i)], 0.0f, 1.0f);
    }
    if (const Raster& m = s.density_mask_raster; m.width > 0) {  // stretched over the world, north row first
      const double v = (h > 1 ? double(h - 1 - j) / double(h - 1) : 0.0) * double(m.height - 1);
      const int r0 = int(v), r1 = std::min(r0 + 1, m.height - 1);
      const double fv = v - r0;
      for (int i = 0; i < w; ++i) {
        const double u = (w > 1 ? double(i) / double(w - 1) : 0.0) * double(m.width - 1);
        const int c0 = int(u), c1 = std::min(c0 + 1, m.width - 1);
        const double fu = u - c0;
        const double val = (1 - fv) * ((1 - fu) * m.at(c0, r0) + fu * m.at(c1, r0)) + fv * ((1 - fu) * m.at(c0, r1) + fu * m.at(c1, r1));
        row[i] *= float(val / 65535.0);
      }
    }
    for (int i = 0; i < w; ++i) row[i] = std::min(row[i], 1.0f);
  });
  return map;
}

}  // namespace

scatter::TriangleSoup ground_triangles(std::string_view glb, const std::string& name) {
  scatter::TriangleSoup soup;
  for (const auto& p : exporters::read_gltf(glb, name, "")) {
    if (!p.defects.empty()) throw std::runtime_error(name + ": " + p.defects.front());
    const auto base = std::uint32_t(soup.positions.size());
    for (std::size_t k = 0; k < p.data.vertex_count(); ++k) soup.positions.push_back(transform(p.to_world, p.data.positions.data() + 3 * k));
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

ScatterOutput run_scatter(const WorldSpec& spec, const Terrain& terrain, std::string_view lod0_glb, std::string_view roads_glb,
                          const std::function<void(double)>& progress) {
  ScatterOutput out;
  scatter::ScatterInput in;
  in.heights = &terrain.heights;
  in.keep_rejected = spec.scatter.write_rejected;
  for (std::size_t k = 0; k < spec.scatter.species.size(); ++k) {
    const SpeciesSpec& s = spec.scatter.species[k];
    out.names.push_back(s.name);
    out.assets.push_back(load_asset(s, k));
    in.assets.push_back(out.assets.back());
    scatter::SpeciesRules r;
    r.name = s.name;
    r.asset = int(k);
    r.density = s.density / 10000.0;  // per hectare -> per m^2
    r.count = s.count ? *s.count : -1;
    r.spacing = s.spacing;
    r.spacing_others = s.spacing_others;
    r.slope_deg = {s.slope_deg.min, s.slope_deg.max};
    r.altitude = {s.altitude.min, s.altitude.max};
    r.relative_height = {s.relative_height.min, s.relative_height.max};
    r.relative_radius = s.relative_radius;
    r.road_distance = {s.road_distance.min, s.road_distance.max};
    r.priority = s.priority;
    r.priority_radius = s.priority_radius;
    r.yaw_deg = {s.yaw_deg.min, s.yaw_deg.max};
    r.align = s.align;
    r.scale = {s.scale.min, s.scale.max};
    r.seed = std::uint64_t(s.seed);
    r.collide = s.collide;
    in.species.push_back(r);
    in.density.push_back(density_map(spec, s, terrain));
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto terrain_soup = ground_triangles(lod0_glb, "terrain LOD0");
  const auto road_soup = roads_glb.empty() ? scatter::TriangleSoup{} : ground_triangles(roads_glb, "roads");
  const scatter::GroundScene ground(terrain_soup, road_soup, {terrain.heights.origin_x(), terrain.heights.origin_y()});
  out.ground_build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.ground_triangles = ground.triangles();
  in.ground = &ground;
  out.result = scatter::scatter(in, progress);
  return out;
}

}  // namespace worldsmith::pipeline
