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
  j["ue5"]["landscape"] = {
      {"size", {m.width, m.height}},
      {"quads_per_section", l.layout.quads_per_section},
      {"sections_per_component", l.layout.sections_per_component},  // per side: 2 means 2x2
      {"components", {l.layout.components_x, l.layout.components_y}},
      {"location_cm", l.location_cm},
      {"scale", l.scale},
      {"heightmap", "landscape/heightmap.png"}};
  j["stages"] = json::array();
  for (auto& s : m.stages) j["stages"].push_back({{"name", s.name}, {"seconds", s.seconds}});
  j["notes"] = m.notes;
  return j.dump(2) + "\n";
}

}  // namespace worldsmith::exporters
