#include "exporters/road_files.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "exporters/gltf.h"
#include "mesh/tin.h"

namespace worldsmith::exporters {

namespace {

struct Deck {
  std::string name;
  nlohmann::json extras;
  const roads::RoadMesh* mesh;
};

RoadsGlb decks_glb(const std::vector<Deck>& decks, const mesh::Heightfield& field, bool draco,
                   const SharedMaterial& material, const std::string& generator) {
  const double g = mesh::kOutlineGrid;
  RoadsGlb out;
  std::vector<Node> nodes;
  for (const auto& deck : decks) {
    const roads::RoadMesh& m = *deck.mesh;
    // The node sits at the deck's north-west corner and below its lowest point, on the outline grid:
    // local positions are >= 0, small enough for floats to hold the grid exactly, and Draco's origin is 0.
    double x_min = 1e300, y_max = -1e300, lowest = 1e300;
    for (const auto& p : m.positions)
      x_min = std::min(x_min, p[0]), y_max = std::max(y_max, p[1]), lowest = std::min(lowest, p[2]);
    const double x0 = field.origin_x() + std::floor((x_min - field.origin_x()) / g) * g;
    const double y1 = field.origin_y() + std::ceil((y_max - field.origin_y()) / g) * g;
    const double z0 = std::floor(lowest / g) * g;
    Node n;
    n.name = deck.name;
    n.translation = to_gltf({x0, y1, z0});
    n.extras = deck.extras;
    for (std::size_t k = 0; k < m.positions.size(); ++k) {
      const auto& p = m.positions[k];
      const auto q = to_gltf({p[0] - x0, p[1] - y1, p[2] - z0});
      const auto nn = to_gltf({m.normals[k][0], m.normals[k][1], m.normals[k][2]});
      for (int c = 0; c < 3; ++c)
        n.mesh.positions.push_back(float(q[std::size_t(c)])), n.mesh.normals.push_back(float(nn[std::size_t(c)]));
      n.mesh.texcoords.push_back(m.uvs[k][0]);
      n.mesh.texcoords.push_back(m.uvs[k][1]);
    }
    for (const auto& t : m.triangles) n.mesh.indices.insert(n.mesh.indices.end(), t.begin(), t.end());
    out.triangles += m.triangles.size();
    DracoSettings s;
    s.position_step = g;
    s.texcoord_bits = 20;  // v runs in metres along the whole road
    n.draco = s;
    nodes.push_back(std::move(n));
  }
  std::vector<EncodedPrimitive> encoded;
  for (const auto& n : nodes) {
    encoded.push_back(encode_primitive(n.mesh, n.draco));
    const auto& d = encoded.back().decoded;
    // Draco orders vertices its own way, and every position here is on the
    // grid: the decoded positions, rounded to it, must be ours exactly.
    auto on_grid = [&](const std::vector<float>& p, bool measure) {
      std::vector<std::array<long long, 3>> v(p.size() / 3);
      for (std::size_t k = 0; k < p.size(); ++k) {
        const double q = std::round(double(p[k]) / g);
        v[k / 3][k % 3] = static_cast<long long>(q);
        if (measure) out.max_offset = std::max(out.max_offset, std::fabs(double(p[k]) - q * g));
      }
      std::sort(v.begin(), v.end());
      return v;
    };
    if (on_grid(d.positions, true) != on_grid(n.mesh.positions, false))
      throw std::runtime_error(n.name + ": Draco did not give back the deck's vertices");
  }
  // The outline is on Draco's grid, so decoding returns it but for Draco's
  // float dequantisation (it multiplies by 1 / (2^bits - 1)): a float ulp or
  // so. More than that would open the seams.
  if (out.max_offset > kSeamTolerance)
    throw std::runtime_error("roads.glb: Draco moved deck vertices by up to " + std::to_string(out.max_offset) + " m");
  // Without Draco: plain accessors of what Draco decodes, so both files hold the same decks.
  if (!draco)
    for (auto& n : nodes) n.draco.reset();
  out.bytes = assemble_glb(nodes, encoded, material, generator);
  out.position_step = g;
  return out;
}

}  // namespace

RoadsGlb roads_glb(std::span<const roads::Road> roads, const mesh::Heightfield& field, bool draco,
                   const std::string& generator) {
  std::vector<Deck> decks;
  for (const auto& r : roads)
    decks.push_back({"Road_" + r.params.name,
                     {{"road", r.params.name},
                      {"width_m", r.params.width},
                      {"length_m", r.length},
                      {"max_grade", r.params.max_grade}},
                     &r.mesh});
  // Asphalt: dark, rough, untextured; the UVs (u across, v metres along) take a tiling texture.
  return decks_glb(decks, field, draco, SharedMaterial{"Asphalt", std::array<float, 3>{0.045f, 0.045f, 0.05f}, {}, 0.9},
                   generator);
}

RoadsGlb bridges_glb(std::span<const roads::Bridge> bridges, const mesh::Heightfield& field, bool draco,
                     const std::string& generator) {
  std::vector<Deck> decks;
  for (const auto& b : bridges)
    decks.push_back({b.name(),
                     {{"road", b.road},
                      {"length_m", b.length},
                      {"clearance_m", b.clearance},
                      {"water_level_m", b.span.water_level},
                      {"piers", b.piers}},
                     &b.mesh});
  // Concrete, light and rough; the deck's top has the roads' UVs.
  return decks_glb(decks, field, draco, SharedMaterial{"Concrete", std::array<float, 3>{0.42f, 0.41f, 0.39f}, {}, 0.85},
                   generator);
}

std::string roads_json(std::span<const roads::Road> roads, std::span<const roads::Bridge> bridges) {
  // Millimetres are plenty for rebuilding splines, and keep the file small.
  auto mm = [](double v) { return std::round(v * 1000.0) / 1000.0; };
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const auto& r : roads) {
    nlohmann::ordered_json j;
    j["name"] = r.params.name;
    j["planner"] = r.params.planner;
    j["max_grade"] = r.params.max_grade;
    j["width_m"] = r.params.width;
    j["shoulder_m"] = r.params.shoulder;
    j["strength"] = r.params.strength;
    j["cross_fall"] = r.params.cross_fall;
    j["bank"] = r.params.bank;
    j["length_m"] = mm(r.length);
    j["profile_max_grade"] = std::round(r.profile_max_grade * 1e6) / 1e6;
    j["ground_max_grade"] = std::round(r.ground_max_grade * 1e6) / 1e6;
    j["max_cut_m"] = mm(r.max_cut);
    j["max_fill_m"] = mm(r.max_fill);
    j["cross_sections"] = r.sections.size();
    j["deck_error_m"] = mm(r.deck_error);
    j["control_points"] = nlohmann::ordered_json::array();
    for (const auto& p : r.control_points) j["control_points"].push_back({mm(p[0]), mm(p[1])});
    if (r.from > 0.0) j["spline_from_m"] = mm(r.from);  // a stretch after a bridge starts there on the spline
    j["centerline_spacing_m"] = r.spacing;
    j["centerline"] = nlohmann::ordered_json::array();
    for (const auto& p : r.centerline) j["centerline"].push_back({mm(p[0]), mm(p[1]), mm(p[2])});
    // Per centerline point, the deck's fall per metre to the left (a UE spline point's roll is atan of it).
    if (r.params.bank > 0.0) {
      j["superelevation"] = nlohmann::ordered_json::array();
      for (double e : r.superelevation) j["superelevation"].push_back(std::round(e * 1e5) / 1e5);
    }
    list.push_back(std::move(j));
  }
  nlohmann::ordered_json spans = nlohmann::ordered_json::array();
  for (const auto& b : bridges) {
    nlohmann::ordered_json j;
    j["name"] = b.name();
    j["road"] = b.road;
    j["start"] = {mm(b.start[0]), mm(b.start[1]), mm(b.start[2])};
    j["end"] = {mm(b.end[0]), mm(b.end[1]), mm(b.end[2])};
    j["length_m"] = mm(b.length);
    j["water_level_m"] = mm(b.span.water_level);
    j["clearance_m"] = mm(b.clearance);
    j["piers"] = b.piers;
    spans.push_back(std::move(j));
  }
  nlohmann::ordered_json doc;
  doc["axes"] = "world metres: X east, Y north, Z up (the manifest's ue5.landscape places them in UE)";
  doc["roads"] = std::move(list);
  doc["bridges"] = std::move(spans);
  return doc.dump(1) + "\n";
}

}  // namespace worldsmith::exporters
