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

// Every section that is a table, each in turn.
template <class Visit>
void each_section(Visit&& visit) {
  visit(biotope_section());
  visit(base_heightmap_section());
  visit(noise_section());
  visit(octave_override_section());
  visit(warp_section());
  visit(blend_section());
  visit(erosion_section());
  visit(material_section());
  visit(road_section());
  visit(scatter_section());
  visit(species_section());
  visit(landscape_section());
  visit(preview_section());
  visit(meshes_section());
}

}  // namespace

std::string generated_world_schema(const std::string& committed) {
  ordered_json schema = ordered_json::parse(committed);
  each_section([&](const auto& s) { schema["$defs"][s.name] = section_schema(s); });
  return schema.dump(2) + "\n";
}

std::string generated_world_spec_doc(const std::string& committed) {
  std::string out = committed;
  each_section([&](const auto& s) {
    const std::string begin = "<!-- fields: " + s.name + " -->\n", end = "<!-- end fields -->";
    const auto a = out.find(begin);
    if (a == std::string::npos)
      throw std::runtime_error("docs/world-spec.md: no \"" + begin.substr(0, begin.size() - 1) + "\" marker");
    const auto b = out.find(end, a);
    if (b == std::string::npos) throw std::runtime_error("docs/world-spec.md: \"" + s.name + "\" has no end marker");
    out.replace(a + begin.size(), b - a - begin.size(), section_doc_table(s));
  });
  return out;
}

}  // namespace worldsmith::pipeline
