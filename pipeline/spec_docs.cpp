// The schema's and the docs' generated parts, from the section tables.
#include "pipeline/spec_fields.h"
#include "tables/generate.h"

namespace worldsmith::pipeline {

using nlohmann::ordered_json;

namespace {

// Every section that is a table, each in turn.
template <class Visit>
void each_section(Visit&& visit) {
  visit(world_section());
  visit(biotope_section());
  visit(base_heightmap_section());
  visit(noise_section());
  visit(octave_override_section());
  visit(warp_section());
  visit(layout_section());
  visit(site_section());
  visit(blend_section());
  visit(erosion_section());
  visit(water_section());
  visit(material_section());
  visit(road_section());
  visit(scatter_section());
  visit(species_section());
  visit(export_section());
  visit(landscape_section());
  visit(preview_section());
  visit(meshes_section());
}

}  // namespace

std::string generated_world_schema(const std::string& committed) {
  ordered_json schema = ordered_json::parse(committed);
  each_section([&](const auto& s) {
    if (s.name != "world") return void(schema["$defs"][s.name] = tables::section_schema(s));
    const ordered_json top = tables::section_schema(s);
    for (const auto& [k, v] : top.items()) schema[k] = v;  // the top level is the root
  });
  return schema.dump(2) + "\n";
}

std::string generated_world_spec_doc(const std::string& committed) {
  std::string out = committed;
  each_section([&](const auto& s) {
    for (const auto& [name, table] : tables::section_doc_tables(s))
      out = tables::replace_marked(out, name, table, "docs/world-spec.md");
  });
  return out;
}

}  // namespace worldsmith::pipeline
