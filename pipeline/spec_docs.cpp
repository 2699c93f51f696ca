// The schema's and the docs' generated parts, from the section tables.
#include <algorithm>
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
ordered_json property_schema(const Field<T>& f) {
  ordered_json p = f.schema;
  p["description"] = plain_text(f.doc.meaning);
  return p;
}

// A section of kinds: the kind key's schema beside a branch per kind, each
// with that kind's keys and no others.
template <class T>
ordered_json kinds_schema(const Section<T>& s) {
  const auto& kinds = *s.kinds;
  ordered_json out = {{"type", "object"}, {"required", ordered_json::array({kinds.key})}};
  for (const auto& [k, v] : s.extra.items()) out[k] = v;
  ordered_json branches = ordered_json::array(), kind_key = true;
  for (const auto& kind : kinds.names) {
    ordered_json properties = ordered_json::object(), required = ordered_json::array();
    for (const auto& f : s.fields) {
      if (!f.kinds.empty() && std::find(f.kinds.begin(), f.kinds.end(), kind) == f.kinds.end()) continue;
      properties[f.key] = f.key == kinds.key ? ordered_json{{"const", kind}} : property_schema(f);
      if (f.required) required.push_back(f.key);
    }
    branches.push_back(
        {{"type", "object"}, {"properties", properties}, {"additionalProperties", false}, {"required", required}});
  }
  for (const auto& f : s.fields)
    if (f.key == kinds.key) kind_key = property_schema(f);
  out["oneOf"] = branches;
  out["properties"] = {{kinds.key, kind_key}};
  return out;
}

template <class T>
ordered_json section_schema(const Section<T>& s) {
  if (s.kinds) return kinds_schema(s);
  ordered_json out = {{"type", "object"}, {"additionalProperties", false}};
  ordered_json required = ordered_json::array();
  for (const auto& f : s.fields)
    if (f.required) required.push_back(f.key);
  if (!required.empty()) out["required"] = required;
  for (const auto& [k, v] : s.extra.items()) out[k] = v;
  ordered_json properties = ordered_json::object();
  for (const auto& f : s.fields) properties[f.key] = property_schema(f);
  out["properties"] = properties;
  return out;
}

// The rows of the fields `keep` takes.
template <class T, class Keep>
std::string section_doc_table(const Section<T>& s, Keep keep) {
  std::string t = "| Key | Type | Unit | Default | Allowed | Meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& f : s.fields)
    if (keep(f))
      t += "| `" + f.key + "` | " + f.doc.type + " | " + f.doc.unit + " | " + f.doc.default_value + " | " +
           f.doc.allowed + " | " + f.doc.meaning + " |\n";
  return t;
}

// Each generated table by its marker's name: a section's, and in a section of
// kinds one more per kind ("layout.climate") of the keys of that kind alone.
template <class T>
std::vector<std::pair<std::string, std::string>> section_doc_tables(const Section<T>& s) {
  using F = Field<T>;
  if (!s.kinds) return {{s.name, section_doc_table(s, [](const F&) { return true; })}};
  std::vector<std::pair<std::string, std::string>> tables = {
      {s.name, section_doc_table(s, [](const F& f) { return f.kinds.size() != 1; })}};
  for (const auto& kind : s.kinds->names) {
    const auto own = [&kind](const F& f) { return f.kinds.size() == 1 && f.kinds[0] == kind; };
    if (std::any_of(s.fields.begin(), s.fields.end(), own))
      tables.push_back({s.name + "." + kind, section_doc_table(s, own)});
  }
  return tables;
}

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
    if (s.name != "world") return void(schema["$defs"][s.name] = section_schema(s));
    const ordered_json top = section_schema(s);
    for (const auto& [k, v] : top.items()) schema[k] = v;  // the top level is the root
  });
  return schema.dump(2) + "\n";
}

std::string generated_world_spec_doc(const std::string& committed) {
  std::string out = committed;
  each_section([&](const auto& s) {
    for (const auto& [name, table] : section_doc_tables(s)) {
      const std::string begin = "<!-- fields: " + name + " -->\n", end = "<!-- end fields -->";
      const auto a = out.find(begin);
      if (a == std::string::npos)
        throw std::runtime_error("docs/world-spec.md: no \"" + begin.substr(0, begin.size() - 1) + "\" marker");
      const auto b = out.find(end, a);
      if (b == std::string::npos) throw std::runtime_error("docs/world-spec.md: \"" + name + "\" has no end marker");
      out.replace(a + begin.size(), b - a - begin.size(), table);
    }
  });
  return out;
}

}  // namespace worldsmith::pipeline
