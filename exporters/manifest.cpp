#include "exporters/manifest.h"

#include <nlohmann/json.hpp>

#include "worldsmith_version.h"

namespace worldsmith::exporters {

std::string manifest_json(const ManifestInfo& m, const std::vector<WrittenFile>& files) {
  using nlohmann::json;
  json j;
  j["generator"] = std::string("worldsmith ") + WORLDSMITH_VERSION;
  j["world"] = m.world_name;
  j["spec_sha256"] = m.spec_sha256;
  j["inputs"] = json::array();
  for (auto& f : m.inputs) j["inputs"].push_back({{"path", f.path}, {"sha256", f.sha256}});
  j["files"] = json::array();
  for (auto& f : files) j["files"].push_back({{"path", f.path}, {"bytes", f.bytes}, {"sha256", f.sha256}});
  j["size"] = {m.width, m.height};
  j["spacing_m"] = m.spacing;
  j["biotopes"] = m.biotopes;
  j["height_range_m"] = {m.encoding.min_m, m.encoding.max_m};
  j["height_step_m"] = m.encoding.step_m();
  const LandscapeImport& l = m.landscape;
  j["ue5"]["landscape"] = {{"size", {m.width, m.height}},
                           {"quads_per_section", l.layout.quads_per_section},
                           {"sections_per_component", l.layout.sections_per_component},  // per side: 2 means 2x2
                           {"components", {l.layout.components_x, l.layout.components_y}},
                           {"location_cm", l.location_cm},
                           {"scale", l.scale},
                           {"heightmap", "landscape/heightmap.png"}};
  // glTF is Y-up metres and UE's importer converts it; imported at the origin
  // with no rotation and unit scale, the tiles land on the Landscape above.
  j["ue5"]["meshes"] = {{"location_cm", {0, 0, 0}}, {"rotation_deg", {0, 0, 0}}, {"scale", {1, 1, 1}}};
  j["meshes"]["tile_quads"] = m.mesh_tile_quads;
  j["meshes"]["skirt_depth_m"] = m.mesh_skirt_depth_m;
  j["meshes"]["terrain"] = json::array();
  for (const auto& e : m.meshes) {
    json x = {{"path", e.path},
              {"lod", e.lod},
              {"error_bound_m", e.error_bound_m},
              {"max_error_m", e.max_error_m},
              {"triangles", e.triangles},
              {"tiles", e.tiles}};
    x["draco_position_step_m"] = e.draco_position_step_m > 0.0 ? json(e.draco_position_step_m) : json(nullptr);
    if (e.max_triangles) x["max_triangles"] = *e.max_triangles;
    j["meshes"]["terrain"].push_back(x);
  }
  j["meshes"]["roads"] = m.roads_mesh ? json(*m.roads_mesh) : json(nullptr);
  j["meshes"]["water"] = m.water_mesh ? json(*m.water_mesh) : json(nullptr);
  j["meshes"]["bridges"] = m.bridges_mesh ? json(*m.bridges_mesh) : json(nullptr);
  j["bridges"] = m.bridges;
  j["roads"] = json::array();
  for (const auto& r : m.roads)
    j["roads"].push_back({{"name", r.name},
                          {"planner", r.planner},
                          {"length_m", r.length_m},
                          {"width_m", r.width_m},
                          {"max_grade", r.max_grade},
                          {"profile_max_grade", r.profile_max_grade},
                          {"max_cut_m", r.max_cut_m},
                          {"max_fill_m", r.max_fill_m},
                          {"triangles", r.triangles}});
  j["scatter"] = m.scatter;
  j["landform"] = m.landform;
  j["erosion"] = m.erosion;
  j["water"] = m.water;
  j["masks"] = m.masks;
  bool all = true;
  j["qa"]["files"] = json::array();
  for (const auto& q : m.qa) {
    j["qa"]["files"].push_back({{"path", q.path}, {"passed", q.passed}, {"failed_checks", q.failed_checks}});
    all = all && q.passed;
  }
  j["qa"]["passed"] = all;
  j["qa"]["report"] = "qa/report.html";
  j["stages"] = json::array();
  for (auto& s : m.stages) j["stages"].push_back({{"name", s.name}, {"seconds", s.seconds}});
  j["notes"] = m.notes;
  return j.dump(2) + "\n";
}

}  // namespace worldsmith::exporters
