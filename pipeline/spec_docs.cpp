// The schema's and the docs' generated parts, from the section tables.
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "pipeline/spec_fields.h"

namespace worldsmith::pipeline {

using nlohmann::ordered_json;

namespace fields {

// 10000 as 10000, 1000000 as 1e6 (how the docs write big round bounds), others as the spec would.
std::string doc_number(double v) {
  const double a = std::fabs(v);
  if ((a >= 1e5 && a < 1e300) || (a > 0 && a < 1e-4)) {
    const double e = std::round(std::log10(a));
    if (std::pow(10.0, e) == a) return (v < 0 ? "-1e" : "1e") + std::to_string(int(e));
  }
  return spec_reader::fmt(v);
}

ordered_json json_number(double v) {
  if (std::floor(v) == v && std::fabs(v) < 9e15) return std::int64_t(v);
  return v;
}

}  // namespace fields

namespace {

// A docs meaning as plain text: no code marks, no Markdown table escapes.
std::string plain_text(std::string s) {
  std::erase(s, '`');
  for (std::size_t k = s.find("\\|"); k != std::string::npos; k = s.find("\\|", k)) s.erase(k, 1);
  return s;
}

}  // namespace

template <class T>
ordered_json section_schema(const Section<T>& s) {
  ordered_json out = {{"type", "object"}, {"additionalProperties", false}};
  ordered_json required = ordered_json::array();
  for (const auto& f : s.fields)
    if (f.required) required.push_back(f.key);
  if (!required.empty()) out["required"] = required;
  for (const auto& [k, v] : s.extra.items()) out[k] = v;
  ordered_json properties = ordered_json::object();
  for (const auto& f : s.fields) {
    ordered_json p = f.schema;
    p["description"] = plain_text(f.doc.meaning);
    properties[f.key] = p;
  }
  out["properties"] = properties;
  return out;
}

template <class T>
std::string section_doc_table(const Section<T>& s) {
  std::string t = "| Key | Type | Unit | Default | Allowed | Meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& f : s.fields)
    t += "| `" + f.key + "` | " + f.doc.type + " | " + f.doc.unit + " | " + f.doc.default_value + " | " +
         f.doc.allowed + " | " + f.doc.meaning + " |\n";
  return t;
}

template ordered_json section_schema(const Section<ScatterSpec>&);
template std::string section_doc_table(const Section<ScatterSpec>&);
template ordered_json section_schema(const Section<SpeciesSpec>&);
template std::string section_doc_table(const Section<SpeciesSpec>&);
template ordered_json section_schema(const Section<RoadSpec>&);
template ordered_json section_schema(const Section<MeshesSpec>&);
template ordered_json section_schema(const Section<terrain::Biotope>&);
template std::string section_doc_table(const Section<terrain::Biotope>&);
template ordered_json section_schema(const Section<terrain::BaseHeightmap>&);
template std::string section_doc_table(const Section<terrain::BaseHeightmap>&);
template ordered_json section_schema(const Section<terrain::Blend>&);
template std::string section_doc_table(const Section<terrain::Blend>&);
template ordered_json section_schema(const Section<terrain::Warp>&);
template std::string section_doc_table(const Section<terrain::Warp>&);
template ordered_json section_schema(const Section<terrain::NoiseLayer>&);
template std::string section_doc_table(const Section<terrain::NoiseLayer>&);
template std::string section_doc_table(const Section<MeshesSpec>&);
template std::string section_doc_table(const Section<RoadSpec>&);

std::string generated_world_schema(const std::string& committed) {
  ordered_json schema = ordered_json::parse(committed);
  schema["$defs"][scatter_section().name] = section_schema(scatter_section());
  schema["$defs"][species_section().name] = section_schema(species_section());
  schema["$defs"][road_section().name] = section_schema(road_section());
  schema["$defs"][meshes_section().name] = section_schema(meshes_section());
  schema["$defs"][biotope_section().name] = section_schema(biotope_section());
  schema["$defs"][base_heightmap_section().name] = section_schema(base_heightmap_section());
  schema["$defs"][blend_section().name] = section_schema(blend_section());
  schema["$defs"][warp_section().name] = section_schema(warp_section());
  schema["$defs"][noise_section().name] = section_schema(noise_section());
  return schema.dump(2) + "\n";
}

std::string generated_world_spec_doc(const std::string& committed) {
  std::string out = committed;
  auto replace = [&](const std::string& name, const std::string& table) {
    const std::string begin = "<!-- fields: " + name + " -->\n", end = "<!-- end fields -->";
    const auto a = out.find(begin);
    if (a == std::string::npos)
      throw std::runtime_error("docs/world-spec.md: no \"" + begin.substr(0, begin.size() - 1) + "\" marker");
    const auto b = out.find(end, a);
    if (b == std::string::npos) throw std::runtime_error("docs/world-spec.md: \"" + name + "\" has no end marker");
    out.replace(a + begin.size(), b - a - begin.size(), table);
  };
  replace(scatter_section().name, section_doc_table(scatter_section()));
  replace(species_section().name, section_doc_table(species_section()));
  replace(road_section().name, section_doc_table(road_section()));
  replace(meshes_section().name, section_doc_table(meshes_section()));
  replace(biotope_section().name, section_doc_table(biotope_section()));
  replace(base_heightmap_section().name, section_doc_table(base_heightmap_section()));
  replace(blend_section().name, section_doc_table(blend_section()));
  replace(warp_section().name, section_doc_table(warp_section()));
  replace(noise_section().name, section_doc_table(noise_section()));
  return out;
}

}  // namespace worldsmith::pipeline
