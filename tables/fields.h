// Tables of keys: each key of a JSON object stated once, with its reader, its
// JSON Schema and its row in the docs. A reader reads the object through its
// table (tables/reader.h collects the problems); tables/generate.h writes the
// schema and the docs table from the same rows. `T` is what the object is
// read into, `Root` what the whole file is (a key's reader may look at what
// was read before it, or add to it).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "tables/reader.h"

namespace worldsmith::tables {

// The columns of a key's row in the docs (Markdown).
struct FieldDoc {
  std::string type, unit, default_value, allowed, meaning;
};

// One key of an object read into T. `read` reports its own problems through the Obj.
template <class T, class Root>
struct Field {
  std::string key;
  bool required = false;
  FieldDoc doc;
  nlohmann::ordered_json schema;  // the property's schema; "description" is added from doc.meaning
  std::function<void(Obj&, T&, Root&)> read;
  // Read only when this holds of what was read before it (e.g. a planner's own
  // keys); otherwise the key is unknown there. Empty: always.
  std::function<bool(const T&)> when = {};
  // In a section of kinds (Section::kinds): the kinds this key belongs to, in
  // the schema's branch of each and in the docs. Empty: every kind.
  std::vector<std::string> kinds = {};
};

// A section: its keys in the order the docs list them (and the reader reads
// them), and what the schema says of the object beyond its properties.
template <class T, class Root>
struct Section {
  std::string name;  // its $defs entry in the schema and its marker in the docs
  std::vector<Field<T, Root>> fields;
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
  void read(Obj& o, T& x, Root& root) const {
    for (const auto& f : fields) {
      if (kinds && !f.kinds.empty() && std::find(f.kinds.begin(), f.kinds.end(), kinds->of(x)) == f.kinds.end()) {
        if (o.has(f.key)) o.ctx().error(o.at(f.key), "applies to " + word_list(f.kinds) + " " + kinds->noun + " only");
        continue;
      }
      if (!f.when || f.when(x)) f.read(o, x, root);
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

// 10000 as 10000, 1000000 as 1e6 (how the docs write big round bounds), others as a file would.
std::string doc_number(double v);
// Whole numbers as JSON integers.
nlohmann::ordered_json json_number(double v);

// Builders for the common kinds of key. `at` names the member a key is read
// into: a data member pointer (&T::width) or a callable returning a reference.
// Numbers in the docs are written as the file would write them.

template <class T, class Root, class At>
Field<T, Root> number(std::string key, At at, double def, double lo, double hi, std::string unit, std::string meaning,
                      bool required = false) {
  nlohmann::ordered_json s = {{"type", "number"}, {"minimum", json_number(lo)}, {"maximum", json_number(hi)}};
  if (!required) s["default"] = json_number(def);
  return {key,
          required,
          {"number", unit, required ? "required" : "`" + doc_number(def) + "`",
           "`" + doc_number(lo) + ".." + doc_number(hi) + "`", meaning},
          s,
          [key, at, def, lo, hi, required](Obj& o, T& x, Root&) {
            std::invoke(at, x) = o.number(key, def, lo, hi, required);
          }};
}

// One of `names` (a string), stored as its value.
template <class T, class Root, class At, class E>
Field<T, Root> choice(std::string key, At at, const std::vector<std::pair<std::string, E>>& names, E def,
                      std::string meaning) {
  nlohmann::ordered_json values = nlohmann::ordered_json::array();
  std::string allowed, def_name;
  for (const auto& [n, e] : names) {
    values.push_back(n);
    allowed += (allowed.empty() ? "`\"" : ", `\"") + n + "\"`";
    if (e == def && def_name.empty()) def_name = n;
  }
  return {key,
          false,
          {"string", "—", "`\"" + def_name + "\"`", allowed, meaning},
          {{"enum", values}, {"default", def_name}},
          [key, at, names, def](Obj& o, T& x, Root&) { std::invoke(at, x) = o.choice(key, names, def); }};
}

// A number > 0 and at most hi.
template <class T, class Root, class At>
Field<T, Root> above_zero(std::string key, At at, double def, double hi, std::string unit, std::string meaning) {
  nlohmann::ordered_json s = {
      {"type", "number"}, {"exclusiveMinimum", 0}, {"maximum", json_number(hi)}, {"default", json_number(def)}};
  return {key,
          false,
          {"number", unit, "`" + doc_number(def) + "`", "`> 0` .. `" + doc_number(hi) + "`", meaning},
          s,
          [key, at, def, hi](Obj& o, T& x, Root&) { std::invoke(at, x) = positive(o, key, def, hi); }};
}

template <class T, class Root, class At>
Field<T, Root> integer(std::string key, At at, std::int64_t def, std::int64_t lo, std::int64_t hi, std::string unit,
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
          [key, at, def, lo, hi](Obj& o, T& x, Root&) {
            std::invoke(at, x) =
                static_cast<std::remove_reference_t<decltype(std::invoke(at, x))>>(o.integer(key, def, lo, hi));
          }};
}

template <class T, class Root, class At>
Field<T, Root> boolean(std::string key, At at, bool def, std::string meaning) {
  return {key,
          false,
          {"boolean", "—", def ? "`true`" : "`false`", "", meaning},
          {{"type", "boolean"}, {"default", def}},
          [key, at, def](Obj& o, T& x, Root&) { std::invoke(at, x) = o.boolean(key, def); }};
}

// A field read only when `when` holds of what was read before it.
template <class T, class Root>
Field<T, Root> only(Field<T, Root> f, std::type_identity_t<std::function<bool(const T&)>> when) {
  f.when = std::move(when);
  return f;
}

// A key of some of a section's kinds only (Section::kinds).
template <class T, class Root>
Field<T, Root> for_kinds(Field<T, Root> f, std::vector<std::string> kinds) {
  f.kinds = std::move(kinds);
  return f;
}

// Anything else: its schema and docs written out, its reader given.
template <class T, class Root>
Field<T, Root> custom(std::string key, bool required, FieldDoc doc, const char* schema_json,
                      std::type_identity_t<std::function<void(Obj&, T&, Root&)>> read) {
  return {std::move(key), required, std::move(doc), nlohmann::ordered_json::parse(schema_json), std::move(read)};
}

}  // namespace worldsmith::tables
