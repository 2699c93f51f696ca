#include "exporters/water_files.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "exporters/gltf.h"

namespace worldsmith::exporters {

namespace {

std::array<double, 3> ue_cm(double x, double y, double z) { return {100 * x, -100 * y, 100 * z}; }

double round_to(double v, double step) { return std::round(v / step) * step; }

nlohmann::ordered_json cm_point(double x, double y, double z) {
  const auto p = ue_cm(x, y, z);
  return {round_to(p[0], 0.01), round_to(p[1], 0.01), round_to(p[2], 0.01)};
}

}  // namespace

WaterGlb water_glb(const water::Water& water, bool draco, const std::string& generator) {
  WaterGlb out;
  const double g = 1.0 / 256;
  std::vector<Node> nodes;
  for (const auto& m : water::water_meshes(water)) {
    double x0 = 1e300, y1 = -1e300, z0 = 1e300;
    for (const auto& p : m.positions) x0 = std::min(x0, p[0]), y1 = std::max(y1, p[1]), z0 = std::min(z0, p[2]);
    x0 = std::floor(x0 / g) * g, y1 = std::ceil(y1 / g) * g, z0 = std::floor(z0 / g) * g;
    Node n;
    n.name = m.name;
    n.translation = to_gltf({x0, y1, z0});
    n.base_color = std::array<float, 3>{0.05f, 0.18f, 0.28f};
    for (std::size_t k = 0; k < m.positions.size(); ++k) {
      const auto& p = m.positions[k];
      const auto q = to_gltf({p[0] - x0, p[1] - y1, p[2] - z0});
      for (int c = 0; c < 3; ++c) n.mesh.positions.push_back(float(q[std::size_t(c)]));
      n.mesh.normals.insert(n.mesh.normals.end(), {0.0f, 1.0f, 0.0f});  // flat water faces up
      n.mesh.texcoords.push_back(m.uvs[k][0]);
      n.mesh.texcoords.push_back(m.uvs[k][1]);
    }
    for (const auto& t : m.triangles) n.mesh.indices.insert(n.mesh.indices.end(), t.begin(), t.end());
    out.triangles += m.triangles.size();
    if (draco) {
      DracoSettings s;
      s.position_step = 1.0 / 1024;
      s.texcoord_bits = 20;  // v runs in metres along a whole river, lake uvs in metres
      n.draco = s;
    }
    nodes.push_back(std::move(n));
  }
  std::vector<EncodedPrimitive> encoded;
  for (const auto& n : nodes) encoded.push_back(encode_primitive(n.mesh, n.draco));
  out.bytes = assemble_glb(nodes, encoded, "water", generator);
  return out;
}

std::string water_json(const water::Water& water, double tolerance) {
  nlohmann::ordered_json j;
  j["units"] = "cm";
  j["axes"] = "UE (X east, Y south, Z up, left-handed), the frame of scatter/instances.json";
  j["rivers"] = nlohmann::ordered_json::array();
  for (std::size_t r = 0; r < water.rivers.size(); ++r) {
    const auto& river = water.rivers[r];
    if (river.points.size() < 2) continue;
    std::vector<water::Vec2> xy;
    for (const auto& p : river.points) xy.push_back({p.position[0], p.position[1]});
    nlohmann::ordered_json pts = nlohmann::ordered_json::array();
    for (std::size_t k : roads::simplify_polyline(xy, tolerance)) {
      const auto& p = river.points[std::size_t(k)];
      pts.push_back({{"location", cm_point(p.position[0], p.position[1], p.position[2])},
                     {"width", round_to(100 * p.width, 0.1)},
                     {"depth", round_to(100 * p.depth, 0.1)},
                     {"velocity", round_to(100 * p.velocity, 0.1)}});
    }
    nlohmann::ordered_json e = {{"name", "River_" + std::to_string(r)},
                                {"length_m", round_to(river.length, 0.01)},
                                {"end", water::end_name(river.end)}};
    if (river.into >= 0)
      e["into"] = (river.end == water::River::End::river ? "River_"
                                                         : (river.end == water::River::End::sea ? "Sea_" : "Lake_")) +
                  std::to_string(river.into);
    e["points"] = pts;
    j["rivers"].push_back(e);
  }
  j["lakes"] = nlohmann::ordered_json::array();
  j["ocean"] = nullptr;
  for (std::size_t l = 0; l < water.lakes.size(); ++l) {
    const auto& lake = water.lakes[l];
    // UE's lake and ocean bodies take one closed spline: the largest outer
    // ring (islands stand above the level and show through).
    const std::vector<water::Vec2>* outer = nullptr;
    for (const auto& ring : lake.outline)
      if (water::signed_area(ring) > 0 && (!outer || water::signed_area(ring) > water::signed_area(*outer)))
        outer = &ring;
    nlohmann::ordered_json outline = nlohmann::ordered_json::array();
    if (outer) {
      std::vector<water::Vec2> open = *outer;
      open.push_back(open.front());
      const auto keep = roads::simplify_polyline(open, tolerance);
      for (std::size_t k = 0; k + 1 < keep.size(); ++k)
        outline.push_back(cm_point(open[std::size_t(keep[k])][0], open[std::size_t(keep[k])][1], lake.level));
    }
    nlohmann::ordered_json e = {{"name", (lake.sea ? "Sea_" : "Lake_") + std::to_string(l)},
                                {"level_cm", round_to(100 * lake.level, 0.01)},
                                {"area_m2", round_to(lake.area, 0.01)},
                                {"max_depth_m", round_to(lake.max_depth, 0.001)},
                                {"outline", outline}};
    if (lake.sea)
      j["ocean"] = e;
    else
      j["lakes"].push_back(e);
  }
  return j.dump(1) + "\n";
}

}  // namespace worldsmith::exporters
