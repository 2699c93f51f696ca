// One table per spec section (tables/fields.h): each key's reader, its JSON
// Schema and its row in docs/world-spec.md, stated once. The parser reads a
// section through its table; `worldsmith_spec_docs` writes the schema's $defs
// entry and the docs' table from the same one (and a test fails when the
// committed files differ).
#pragma once
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "pipeline/spec.h"
#include "pipeline/spec_reader.h"
#include "tables/fields.h"

namespace worldsmith::pipeline {

using tables::FieldDoc;
// A spec section's key and table (tables/fields.h): read into T, with the whole spec at hand.
template <class T>
using Field = tables::Field<T, WorldSpec>;
template <class T>
using Section = tables::Section<T, WorldSpec>;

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
const Section<terrain::Material>& material_section();
const Section<terrain::ErosionParams>& erosion_section();
const Section<water::WaterParams>& water_section();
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

using tables::doc_number;
using tables::for_kinds;
using tables::json_number;
using tables::only;

template <class T, class... A>
Field<T> number(A&&... a) {
  return tables::number<T, WorldSpec>(std::forward<A>(a)...);
}
template <class T, class... A>
Field<T> choice(A&&... a) {
  return tables::choice<T, WorldSpec>(std::forward<A>(a)...);
}
template <class T, class... A>
Field<T> above_zero(A&&... a) {
  return tables::above_zero<T, WorldSpec>(std::forward<A>(a)...);
}
template <class T, class... A>
Field<T> integer(A&&... a) {
  return tables::integer<T, WorldSpec>(std::forward<A>(a)...);
}
template <class T, class... A>
Field<T> boolean(A&&... a) {
  return tables::boolean<T, WorldSpec>(std::forward<A>(a)...);
}
template <class T>
Field<T> custom(std::string key, bool required, FieldDoc doc, const char* schema_json,
                std::function<void(spec_reader::Obj&, T&, WorldSpec&)> read) {
  return tables::custom<T, WorldSpec>(std::move(key), required, std::move(doc), schema_json, std::move(read));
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

}  // namespace fields
}  // namespace worldsmith::pipeline
