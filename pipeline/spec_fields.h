// One table per spec section: each key's reader, its JSON Schema and its row
// in docs/world-spec.md, stated once. The parser reads a section through its
// table; `worldsmith_spec_docs` writes the schema's $defs entry and the docs'
// table from the same one (and a test fails when the committed files differ).
#pragma once
#include <algorithm>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "pipeline/spec.h"
#include "pipeline/spec_reader.h"

namespace worldsmith::pipeline {

// The columns of a key's row in docs/world-spec.md (Markdown).
struct FieldDoc {
  std::string type, unit, default_value, allowed, meaning;
};

// One key of a section read into T. `read` reports its own problems through the Obj.
template <class T>
struct Field {
  std::string key;
  bool required = false;
  FieldDoc doc;
  nlohmann::ordered_json schema;  // the property's schema; "description" is added from doc.meaning
  std::function<void(spec_reader::Obj&, T&, WorldSpec&)> read;
  // Read only when this holds of what was read before it (e.g. a planner's own
  // keys); otherwise the key is unknown there. Empty: always.
  std::function<bool(const T&)> when = {};
  // In a section of kinds (Section::kinds): the kinds this key belongs to, in
  // the schema's branch of each and in the docs. Empty: every kind.
  std::vector<std::string> kinds = {};
};

// A section: its keys in the order the docs list them (and the parser reads
// them), and what the schema says of the object beyond its properties.
template <class T>
struct Section {
  std::string name;  // its $defs entry in schema/world.schema.json and its marker in the docs
  std::vector<Field<T>> fields;
  nlohmann::ordered_json extra = nlohmann::ordered_json::object();  // e.g. "oneOf", after "required"
  // A section whose keys depend on a kind key read first (a layout's "type"):
  // its name, every kind in order, the kind of what was read so far, and what
  // a kind is in messages ("layouts"). The schema has a branch per kind, the
  // docs a table per kind of the keys of that kind only.
  struct Kinds {
    std::string key;
    std::vector<std::string> names;
    std::function<std::string(const T&)> of;
    std::string noun;
  };
  std::optional<Kinds> kinds = std::nullopt;

  // A key of another kind is refused with the kinds it applies to.
  void read(spec_reader::Obj& o, T& x, WorldSpec& w) const {
    for (const auto& f : fields) {
      if (kinds && !f.kinds.empty() && std::find(f.kinds.begin(), f.kinds.end(), kinds->of(x)) == f.kinds.end()) {
        if (o.has(f.key)) o.ctx().error(o.at(f.key), "applies to " + word_list(f.kinds) + " " + kinds->noun + " only");
        continue;
      }
      if (!f.when || f.when(x)) f.read(o, x, w);
    }
  }

 private:
  static std::string word_list(const std::vector<std::string>& words) {
    std::string s;
    for (std::size_t k = 0; k < words.size(); ++k)
      s += (k == 0 ? "" : k + 1 == words.size() ? " and " : ", ") + words[k];
    return s;
  }
};

// An octave override as it is read: its range depends on the enclosing layer's octaves.
struct OctaveOverrideRead {
  terrain::OctaveOverride value;
  int octaves = 1;
};

// The sections the parser reads by table.
const Section<SpeciesSpec>& species_section();
const Section<ScatterSpec>& scatter_section();
const Section<RoadSpec>& road_section();
const Section<ExportSpec>& landscape_section();
const Section<ExportSpec>& preview_section();
const Section<MeshesSpec>& meshes_section();
const Section<terrain::Biotope>& biotope_section();
const Section<terrain::BaseHeightmap>& base_heightmap_section();
const Section<terrain::Blend>& blend_section();
const Section<terrain::Warp>& warp_section();
const Section<terrain::NoiseLayer>& noise_section();
const Section<OctaveOverrideRead>& octave_override_section();
const Section<terrain::Layout>& layout_section();
const Section<terrain::Site>& site_section();
const Section<ExportSpec>& export_section();
// The top level: the schema's root rather than a $defs entry.
const Section<WorldSpec>& world_section();

// The committed files with every generated part replaced by what the tables
// say now. A part is a $defs entry, or the lines between
// "<!-- fields: NAME -->" and "<!-- end fields -->" in the docs.
std::string generated_world_schema(const std::string& committed);
std::string generated_world_spec_doc(const std::string& committed);

// Builders for the common kinds of key. `at` names the member a key is read
// into: a data member pointer (&T::width) or a callable returning a reference.
// Numbers in the docs are written as the spec would write them.
namespace fields {

std::string doc_number(double v);
nlohmann::ordered_json json_number(double v);

template <class T, class At>
Field<T> number(std::string key, At at, double def, double lo, double hi, std::string unit, std::string meaning,
                bool required = false) {
  nlohmann::ordered_json s = {{"type", "number"}, {"minimum", json_number(lo)}, {"maximum", json_number(hi)}};
  if (!required) s["default"] = json_number(def);
  return {key,
          required,
          {"number", unit, required ? "required" : "`" + doc_number(def) + "`",
           "`" + doc_number(lo) + ".." + doc_number(hi) + "`", meaning},
          s,
          [key, at, def, lo, hi, required](spec_reader::Obj& o, T& x, WorldSpec&) {
            std::invoke(at, x) = o.number(key, def, lo, hi, required);
          }};
}

// One of `names` (a string), stored as its value.
template <class T, class At, class E>
Field<T> choice(std::string key, At at, const std::vector<std::pair<std::string, E>>& names, E def,
                std::string meaning) {
  nlohmann::ordered_json values = nlohmann::ordered_json::array();
  std::string allowed, def_name;
  for (const auto& [n, e] : names) {
    values.push_back(n);
    allowed += (allowed.empty() ? "`\"" : ", `\"") + n + "\"`";
    if (e == def && def_name.empty()) def_name = n;
  }
  return {
      key,
      false,
      {"string", "—", "`\"" + def_name + "\"`", allowed, meaning},
      {{"enum", values}, {"default", def_name}},
      [key, at, names, def](spec_reader::Obj& o, T& x, WorldSpec&) { std::invoke(at, x) = o.choice(key, names, def); }};
}

// A number > 0 and at most hi.
template <class T, class At>
Field<T> above_zero(std::string key, At at, double def, double hi, std::string unit, std::string meaning) {
  nlohmann::ordered_json s = {
      {"type", "number"}, {"exclusiveMinimum", 0}, {"maximum", json_number(hi)}, {"default", json_number(def)}};
  return {key,
          false,
          {"number", unit, "`" + doc_number(def) + "`", "`> 0` .. `" + doc_number(hi) + "`", meaning},
          s,
          [key, at, def, hi](spec_reader::Obj& o, T& x, WorldSpec&) {
            std::invoke(at, x) = spec_reader::positive(o, key, def, hi);
          }};
}

template <class T, class At>
Field<T> integer(std::string key, At at, std::int64_t def, std::int64_t lo, std::int64_t hi, std::string unit,
                 std::string meaning) {
  const bool full = lo == INT64_MIN && hi == INT64_MAX;
  nlohmann::ordered_json s = {{"type", "integer"}};
  if (!full) s["minimum"] = lo, s["maximum"] = hi;
  s["default"] = def;
  return {key,
          false,
          {"integer", unit, "`" + doc_number(double(def)) + "`",
           full ? "int64" : "`" + doc_number(double(lo)) + ".." + doc_number(double(hi)) + "`", meaning},
          s,
          [key, at, def, lo, hi](spec_reader::Obj& o, T& x, WorldSpec&) {
            std::invoke(at, x) =
                static_cast<std::remove_reference_t<decltype(std::invoke(at, x))>>(o.integer(key, def, lo, hi));
          }};
}

template <class T, class At>
Field<T> boolean(std::string key, At at, bool def, std::string meaning) {
  return {key,
          false,
          {"boolean", "—", def ? "`true`" : "`false`", "", meaning},
          {{"type", "boolean"}, {"default", def}},
          [key, at, def](spec_reader::Obj& o, T& x, WorldSpec&) { std::invoke(at, x) = o.boolean(key, def); }};
}

// [min, max], each end in lo..hi (above lo when lo_open); with `nulls` an end
// may be null for "unbounded".
template <class T, class At>
Field<T> interval(std::string key, At at, scatter::Interval def, double lo, double hi, bool lo_open, bool nulls,
                  std::string unit, std::string meaning) {
  using nlohmann::ordered_json;
  ordered_json end = {{"type", nulls ? ordered_json::array({"number", "null"}) : ordered_json("number")}};
  if (lo_open)
    end["exclusiveMinimum"] = json_number(lo);
  else
    end["minimum"] = json_number(lo);
  end["maximum"] = json_number(hi);
  auto end_value = [](double v) { return std::fabs(v) >= 1e300 ? ordered_json(nullptr) : json_number(v); };
  auto end_text = [](double v) { return std::fabs(v) >= 1e300 ? std::string("null") : doc_number(v); };
  ordered_json s = {{"type", "array"}, {"prefixItems", {end, end}},
                    {"minItems", 2},   {"maxItems", 2},
                    {"items", false},  {"default", {end_value(def.min), end_value(def.max)}}};
  std::string allowed = lo_open ? "each `> " + doc_number(lo) + "` .. `" + doc_number(hi) + "`"
                                : "each `" + doc_number(lo) + ".." + doc_number(hi) + "`";
  allowed += nulls ? " or `null` (unbounded); min <= max" : "; min <= max (no nulls)";
  return {key,
          false,
          {"`[min, max]`", unit, "`[" + end_text(def.min) + ", " + end_text(def.max) + "]`", allowed, meaning},
          s,
          [key, at, def, lo, hi, lo_open, nulls](spec_reader::Obj& o, T& x, WorldSpec&) {
            std::invoke(at, x) = spec_reader::parse_interval(o, key, def, lo, hi, lo_open, nulls);
          }};
}

// A field read only when `when` holds of what was read before it.
template <class T>
Field<T> only(Field<T> f, std::function<bool(const T&)> when) {
  f.when = std::move(when);
  return f;
}

// A key of some of a section's kinds only (Section::kinds).
template <class T>
Field<T> for_kinds(Field<T> f, std::vector<std::string> kinds) {
  f.kinds = std::move(kinds);
  return f;
}

// Anything else: its schema and docs written out, its reader given.
template <class T>
Field<T> custom(std::string key, bool required, FieldDoc doc, const char* schema_json,
                std::function<void(spec_reader::Obj&, T&, WorldSpec&)> read) {
  return {std::move(key), required, std::move(doc), nlohmann::ordered_json::parse(schema_json), std::move(read)};
}

}  // namespace fields
}  // namespace worldsmith::pipeline
