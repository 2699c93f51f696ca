// A table's generated parts: its JSON Schema (a $defs entry, or a schema's
// root) and its Markdown tables, and the committed file with a generated
// table put between its "<!-- fields: NAME -->" and "<!-- end fields -->"
// markers. A test compares each committed file with what its tables say.
#pragma once
#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "tables/fields.h"

namespace worldsmith::tables {

// A docs meaning as plain text: no code marks, no Markdown table escapes.
std::string plain_text(std::string s);

// `text` with the table marked `name` replaced; `file` names it in the error when a marker is missing.
std::string replace_marked(const std::string& text, const std::string& name, const std::string& table,
                           const std::string& file);

template <class T, class Root>
nlohmann::ordered_json property_schema(const Field<T, Root>& f) {
  nlohmann::ordered_json p = f.schema;
  p["description"] = plain_text(f.doc.meaning);
  return p;
}

// A section of kinds: the kind key's schema beside a branch per kind, each
// with that kind's keys and no others.
template <class T, class Root>
nlohmann::ordered_json kinds_schema(const Section<T, Root>& s) {
  using nlohmann::ordered_json;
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

template <class T, class Root>
nlohmann::ordered_json section_schema(const Section<T, Root>& s) {
  using nlohmann::ordered_json;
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

// The docs rows of the fields `keep` takes.
template <class T, class Root, class Keep>
std::string section_doc_table(const Section<T, Root>& s, Keep keep) {
  std::string t = "| Key | Type | Unit | Default | Allowed | Meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& f : s.fields)
    if (keep(f))
      t += "| `" + f.key + "` | " + f.doc.type + " | " + f.doc.unit + " | " + f.doc.default_value + " | " +
           f.doc.allowed + " | " + f.doc.meaning + " |\n";
  return t;
}

// Each generated table by its marker's name: a section's, and in a section of
// kinds one more per kind ("layout.climate") of the keys of that kind alone.
template <class T, class Root>
std::vector<std::pair<std::string, std::string>> section_doc_tables(const Section<T, Root>& s) {
  using F = Field<T, Root>;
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

}  // namespace worldsmith::tables
