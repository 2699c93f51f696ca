#include "qa/rules.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "exporters/input_file.h"
#include "exporters/json_input.h"
#include "mesh/error.h"
#include "tables/generate.h"

namespace worldsmith::qa {

const std::vector<CheckInfo>& known_checks() {
  using S = Severity;
  static const std::vector<CheckInfo> checks = {
      {"structure", S::error, "primitive",
       "an accessor runs past its buffer, a sparse index or a Draco stream is bad, an attribute's count differs from "
       "POSITION's, a triangle list's index count is not a multiple of 3"},
      {"position_bounds", S::error, "primitive",
       "POSITION's min/max are missing or differ from the data (Draco: by more than its quantisation)"},
      {"primitive_mode", S::info, "primitive", "points or lines: reported, not checked as a surface"},
      {"indices", S::error, "primitive", "an index names no vertex"},
      {"finite_positions", S::error, "primitive", "a position is NaN or infinite"},
      {"degenerate_triangles", S::warning, "primitive",
       "a triangle has (nearly) zero area or repeats a corner after welding"},
      {"duplicate_vertices", S::info, "primitive", "two vertices agree in position and every attribute"},
      {"attribute_seams", S::info, "primitive",
       "several vertices share a position (UV or normal seams): welded for the surface checks"},
      {"non_manifold_edges", S::warning, "primitive", "an edge of the welded surface has more than two triangles"},
      {"winding", S::warning, "primitive", "two triangles share an edge in the same direction"},
      {"non_manifold_vertices", S::warning, "primitive", "a vertex's triangles are not one fan"},
      {"open_boundaries", S::info, "primitive", "the welded surface has more boundary loops than max_boundary_loops"},
      {"self_intersections", S::warning, "primitive",
       "two triangles cross other than in a shared edge or corner; the finding is the segment where they meet"},
      {"normals", S::error, "primitive", "a normal is not a finite unit vector, or none when require_normals"},
      {"normal_orientation", S::warning, "primitive", "a normal points against the side its triangles face"},
      {"texcoords", S::error, "primitive", "a UV is not finite, or no TEXCOORD_0 when require_texcoords"},
      {"tangents", S::error, "primitive", "TANGENT is not a unit xyz with w = +1 or -1"},
      {"colors", S::warning, "primitive", "a COLOR_n value is not finite or outside 0..1"},
      {"skin", S::error, "primitive",
       "weights do not sum to 1 or are negative, a joint index is past the skin's joints, or JOINTS_n without "
       "WEIGHTS_n"},
      {"morph_targets", S::error, "primitive",
       "a target's attribute has another count than POSITION, or a value that is not finite"},
      {"scale", S::warning, "primitive", "the bounding box diagonal is outside min_extent_m..max_extent_m"},
      {"triangle_budget", S::error, "primitive", "more than max_triangles"},
      {"images", S::error, "file", "an image is missing, empty, or not a PNG, JPEG, WebP or KTX2 file"},
      {"compression", S::error, "file",
       "an EXT_meshopt_compression buffer view does not decode (its accessors then fail structure)"},
      {"references", S::error, "file", "a node names a mesh, skin or child node that does not exist"},
      {"nothing_checked", S::error, "file", "the file has no triangle to check"},
      {"file_triangle_budget", S::error, "file", "more than max_file_triangles in the file"},
      {"tile_borders", S::error, "terrain",
       "where two tiles' ground boxes share a side, a vertex on it has no partner (a crack or T-junction)"},
      {"heightmap_error", S::error, "terrain",
       "with --heightmap: the largest vertical distance to the heightmap exceeds the stated bound"},
      {"road_seams", S::error, "terrain",
       "in a build: a road outline edge is not a terrain hole edge, or the other way round"},
  };
  return checks;
}

Severity Rules::of(const std::string& check) const {
  const auto it = severity.find(check);
  return it == severity.end() ? Severity::error : it->second;
}

RuleSet profile(std::string_view name) {
  RuleSet r;
  // Strict: every check an error but the two that only describe the asset.
  for (const auto& c : known_checks()) {
    const bool descriptive =
        std::string_view(c.name) == "attribute_seams" || std::string_view(c.name) == "primitive_mode";
    r.base.severity[c.name] = name == "strict" && !descriptive ? Severity::error : c.severity;
  }
  return r;
}

namespace {

using nlohmann::json;
using tables::Ctx;
using tables::Obj;
using Field = tables::Field<Rules, RuleSet>;
using Section = tables::Section<Rules, RuleSet>;

std::vector<std::string> check_names() {
  std::vector<std::string> n;
  for (const auto& c : known_checks()) n.push_back(c.name);
  return n;
}

// A number >= lo (a whole one when `whole`, at most `hi` when given); `set` stores it. A budget beyond any file
// is no budget: values are capped at 1e18.
Field limit(std::string key, double lo, bool whole, std::string unit, std::optional<double> def,
            std::string doc_default, std::string meaning, std::function<void(Rules&, double)> set) {
  nlohmann::ordered_json s = {{"type", whole ? "integer" : "number"}, {"minimum", tables::json_number(lo)}};
  if (def) s["default"] = tables::json_number(*def);
  return {key,
          false,
          {whole ? "integer" : "number", std::move(unit), std::move(doc_default), "`>= " + tables::doc_number(lo) + "`",
           std::move(meaning)},
          s,
          [key, lo, whole, set](Obj& o, Rules& r, RuleSet&) {
            const json* v = o.get(key);
            if (!v) return;
            if (!v->is_number() || !std::isfinite(v->get<double>()) || v->get<double>() < lo ||
                (whole && v->get<double>() != std::floor(v->get<double>())))
              return o.ctx().error(o.at(key), std::string("expected ") + (whole ? "a whole number" : "a number") +
                                                  " >= " + json(lo).dump() + ", got " + v->dump());
            set(r, std::min(v->get<double>(), 1e18));
          }};
}

Field flag(std::string key, std::optional<bool> def, std::string doc_default, std::string meaning,
           std::function<void(Rules&, bool)> set) {
  nlohmann::ordered_json s = {{"type", "boolean"}};
  if (def) s["default"] = *def;
  return {key,
          false,
          {"boolean", "—", std::move(doc_default), "", std::move(meaning)},
          s,
          [key, set](Obj& o, Rules& r, RuleSet&) {
            const json* v = o.get(key);
            if (!v) return;
            if (!v->is_boolean()) return o.ctx().error(o.at(key), "expected true or false, got " + v->dump());
            set(r, v->get<bool>());
          }};
}

// Words for people and editors: any value, not read.
Field words(std::string key, std::string meaning) {
  return {
      key, false, {"string", "—", "—", "", std::move(meaning)}, {{"type", "string"}}, [key](Obj& o, Rules&, RuleSet&) {
        o.get(key);
      }};
}

// Severities by check name; `inherits` says where an unnamed check's comes from.
Field checks(const std::string& inherits) {
  nlohmann::ordered_json properties = nlohmann::ordered_json::object();
  for (const auto& c : known_checks())
    properties[c.name] = {{"$ref", "#/$defs/severity"},
                          {"description", std::string(c.finds) + " (scope " + c.scope +
                                              "; default profile: " + severity_name(c.severity) + ")."}};
  return {"checks",
          false,
          {"object `{check: severity}`", "—", "—",
           "check names ([Checks](#checks)); `\"error\"`, `\"warning\"`, `\"info\"`, `\"off\"`",
           "Severities by check name: `\"error\"` fails the file, `\"warning\"` and `\"info\"` are reported, `\"off\"` "
           "drops the check. Checks not named keep " +
               inherits + "."},
          {{"type", "object"}, {"additionalProperties", false}, {"properties", properties}},
          [](Obj& o, Rules& r, RuleSet&) {
            const json* v = o.get("checks");
            if (!v) return;
            Ctx& ctx = o.ctx();
            if (!v->is_object())
              return ctx.error(o.at("checks"), "expected an object of check names and severities, got " + v->dump());
            const auto names = check_names();
            static const std::map<std::string, Severity> levels = {{"error", Severity::error},
                                                                   {"warning", Severity::warning},
                                                                   {"info", Severity::info},
                                                                   {"off", Severity::off}};
            for (const auto& [name, level] : v->items()) {
              const std::string at = o.at("checks") + "/" + exporters::pointer_token(name);
              if (std::find(names.begin(), names.end(), name) == names.end()) {
                ctx.error(at, "unknown check" + did_you_mean(name, names));
                continue;
              }
              const auto it = level.is_string() ? levels.find(level.get<std::string>()) : levels.end();
              if (it == levels.end()) {
                ctx.error(at, "expected \"error\", \"warning\", \"info\" or \"off\", got " + level.dump() +
                                  (level.is_string()
                                       ? did_you_mean(level.get<std::string>(), {"error", "warning", "info", "off"})
                                       : ""));
                continue;
              }
              r.severity[name] = r.stated[name] = it->second;
            }
          }};
}

// The keys of both levels: the top of the file and each override.
std::vector<Field> rule_fields(const std::string& inherits) {
  const MeshRules d;
  return {
      checks(inherits),
      limit("max_triangles", 1, true, "triangles", std::nullopt, "none",
            "The triangle budget of each primitive (`triangle_budget`). Unset: no budget.",
            [](Rules& r, double n) { r.mesh.max_triangles = std::size_t(n); }),
      limit(
          "max_file_triangles", 1, true, "triangles", std::nullopt, "none",
          "The triangle budget of the whole file (adds the `file_triangle_budget` check). Unset: no budget, no check.",
          [](Rules& r, double n) { r.max_file_triangles = std::size_t(n); }),
      limit("max_boundary_loops", 0, true, "loops", std::nullopt, "0 (1 for terrain tiles)",
            "Boundary loops (holes and outlines) a primitive's welded surface may have before `open_boundaries` "
            "reports them. Unset: 0, or 1 for a terrain tile (and any number for a terrain tile cut by roads).",
            [](Rules& r, double n) { r.max_boundary_loops = std::size_t(n); }),
      limit("min_extent_m", 0, false, "m", d.min_extent_m, "`" + tables::doc_number(d.min_extent_m) + "`",
            "The smallest bounding box diagonal in metres before `scale` reports the primitive; at most "
            "`max_extent_m`.",
            [](Rules& r, double n) { r.mesh.min_extent_m = n; }),
      [&] {
        Field f = limit("max_extent_m", 0, false, "m", d.max_extent_m, "`" + tables::doc_number(d.max_extent_m) + "`",
                        "The largest bounding box diagonal in metres before `scale` reports the primitive; at least "
                        "`min_extent_m` (for an override, with the values it inherits).",
                        [](Rules& r, double n) { r.mesh.max_extent_m = n; });
        f.read = [read = f.read](Obj& o, Rules& r, RuleSet& set) {
          read(o, r, set);
          if (r.mesh.min_extent_m > r.mesh.max_extent_m)
            o.ctx().error(o.at("min_extent_m"), "larger than max_extent_m");
        };
        return f;
      }(),
      limit("normal_length_tolerance", 0, false, "—", d.normal_length_tolerance,
            "`" + tables::doc_number(d.normal_length_tolerance) + "`",
            "How far a normal's length may be from 1 (`normals`).",
            [](Rules& r, double n) { r.mesh.normal_length_tolerance = n; }),
      [&] {
        Field f = limit("weld_tolerance", 0, false, "x box diagonal", d.weld_tolerance,
                        "`" + tables::doc_number(d.weld_tolerance) + "`",
                        "Positions closer than this times the bounding box diagonal are one vertex of the surface "
                        "(welding for the topology checks); 0 welds equal positions only.",
                        [](Rules& r, double n) { r.mesh.weld_tolerance = std::min(n, 0.01); });
        f.schema["maximum"] = 0.01;
        f.doc.allowed = "`0..0.01`";
        f.read = [read = f.read](Obj& o, Rules& r, RuleSet& set) {
          read(o, r, set);
          const json* v = o.get("weld_tolerance");
          if (v && v->is_number() && v->get<double>() > 0.01)
            o.ctx().error(o.at("weld_tolerance"),
                          "expected at most 0.01 (a hundredth of the bounding box), got " + v->dump());
        };
        return f;
      }(),
      limit("max_error_m", 0, false, "m", std::nullopt, "none",
            "With `--heightmap`: the bound `heightmap_error` holds a file to when the file's nodes state no "
            "`error_bound_m`, in metres. Unset: the error is only measured.",
            [](Rules& r, double n) { r.max_error_m = n; }),
      flag("require_normals", d.require_normals, d.require_normals ? "`true`" : "`false`",
           "A primitive without NORMAL is a `normals` finding.", [](Rules& r, bool b) { r.mesh.require_normals = b; }),
      flag("require_texcoords", d.require_texcoords, d.require_texcoords ? "`true`" : "`false`",
           "A primitive without TEXCOORD_0 is a `texcoords` finding.",
           [](Rules& r, bool b) { r.mesh.require_texcoords = b; }),
      flag("terrain", std::nullopt, "from the file",
           "Check the files as terrain tiles: `open_boundaries` becomes an error (unless `checks` names it) with one "
           "outline allowed, and `tile_borders` runs across the file's tiles. Unset: files whose nodes carry "
           "worldsmith's tile extras are terrain.",
           [](Rules& r, bool b) { r.terrain = b; }),
  };
}

void apply(Ctx& ctx, const json& j, const std::string& at, bool top, Rules& r, RuleSet& set);

const Section& override_section() {
  static const Section section = [] {
    Section s{"override",
              rule_fields("the severity from the top level and the earlier overrides"),
              {{"description",
                "Rules for the files one glob (or one of several) matches, on top of the top-level rules and the "
                "earlier overrides."}}};
    s.fields.push_back(
        {"match",
         true,
         {"string or array of strings", "—", "required", "a path glob, or a non-empty list of them",
          "A path glob or a non-empty list of them, matched against the file's path relative to the directory given "
          "to `worldsmith qa` (`\"/\"`-separated): `*` and `?` within one segment, `**` any number of segments."},
         {{"oneOf", {{{"type", "string"}}, {{"type", "array"}, {"items", {{"type", "string"}}}, {"minItems", 1}}}}},
         [](Obj& o, Rules&, RuleSet&) {
           const json* v = o.get("match");
           if (!v) return;
           const bool ok =
               v->is_string() || (v->is_array() && !v->empty() &&
                                  std::all_of(v->begin(), v->end(), [](const auto& g) { return g.is_string(); }));
           if (!ok) o.ctx().error(o.at("match"), "expected a path glob or a non-empty list of them, got " + v->dump());
         }});
    s.fields.push_back(words("description", "Words for people; not read."));
    return s;
  }();
  return section;
}

const Section& rules_section() {
  static const Section section = [] {
    Section s{"rules", rule_fields("the profile's severity")};
    s.fields.push_back(words("$schema", "The schema of this file, for editors; not read."));
    s.fields.push_back(words("description", "Words for people; not read."));
    s.fields.push_back(
        {"profile",
         false,
         {"string", "—", "`\"default\"`", "`\"default\"`, `\"strict\"`",
          "The severities to start from: `\"default\"` fails only what breaks import or rendering; `\"strict\"` "
          "makes every check an error but `attribute_seams` and `primitive_mode`."},
         {{"enum", {"default", "strict"}}, {"default", "default"}},
         [](Obj& o, Rules&, RuleSet&) {
           const json* v = o.get("profile");  // chosen before the rules are read (parse_rules)
           if (v && (!v->is_string() || (*v != "default" && *v != "strict")))
             o.ctx().error(o.at("profile"), "expected \"default\" or \"strict\", got " + v->dump());
         }});
    // Last: each override starts from every top-level rule.
    s.fields.push_back(
        {"overrides",
         false,
         {"array of override objects", "—", "`[]`", "each with a `match` (below)",
          "Rules for the files whose path (relative to the directory given to `worldsmith qa`) matches a glob. "
          "Every matching override applies, in order: later ones win."},
         {{"type", "array"}, {"items", {{"$ref", "#/$defs/override"}}}},
         [](Obj& o, Rules& base, RuleSet& set) {
           const json* list = o.get("overrides");
           if (!list) return;
           if (!list->is_array())
             return o.ctx().error(o.at("overrides"),
                                  "expected a list of {\"match\": glob, rules...}, got " + list->dump());
           for (std::size_t k = 0; k < list->size(); ++k) {
             const json& item = (*list)[k];
             const std::string at = o.at("overrides") + "/" + std::to_string(k);
             Rules scratch = base;
             apply(o.ctx(), item, at, false, scratch, set);
             if (!item.is_object() || !item.contains("match")) {
               o.ctx().error(at, "no \"match\" glob");
               continue;
             }
             RuleSet::Override ov;
             const auto& m = item["match"];
             if (m.is_string())
               ov.globs = {m.get<std::string>()};
             else if (m.is_array())
               for (const auto& g : m)
                 if (g.is_string()) ov.globs.push_back(g.get<std::string>());
             ov.rules = item;
             set.overrides.push_back(std::move(ov));
           }
         }});
    return s;
  }();
  return section;
}

// One object of rules (the file's top level or an override) onto `r`; every
// problem goes to the context with its JSON path.
void apply(Ctx& ctx, const json& j, const std::string& at, bool top, Rules& r, RuleSet& set) {
  if (!j.is_object()) return ctx.error(at.empty() ? "/" : at, "expected an object of rules, got " + j.dump());
  Obj o(ctx, &j, at);
  (top ? rules_section() : override_section()).read(o, r, set);
  // The other level's keys, by name.
  for (const char* key :
       top ? std::vector<const char*>{"match"} : std::vector<const char*>{"profile", "overrides", "$schema"})
    if (o.has(key)) ctx.error(o.at(key), top ? "only inside an override" : "only at the top level");
}

}  // namespace

RuleSet parse_rules(const nlohmann::json& j, const std::string& source) {
  std::string name = "default";
  if (j.is_object() && j.contains("profile") && j["profile"].is_string()) name = j["profile"].get<std::string>();
  RuleSet set = profile(name == "strict" ? "strict" : "default");
  Ctx ctx{source, "", {}, "unknown rule"};
  apply(ctx, j, "", true, set.base, set);
  if (!ctx.errors.empty()) {
    std::string text;
    for (const auto& e : ctx.errors) text += "\n  " + e;
    throw InputError(source + ": " + std::to_string(ctx.errors.size()) + " problem" +
                     (ctx.errors.size() == 1 ? "" : "s") + " in the rules file:" + text);
  }
  return set;
}

RuleSet read_rules(const std::string& path) {
  if (const std::string odd = exporters::irregular_file(path); !odd.empty())
    throw InputError(path + ": expected a regular file, got " + odd);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the rules file for reading");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  nlohmann::json j;
  try {
    j = exporters::parse_json_input(text, 64);  // no recursion, duplicate keys refused
  } catch (const std::exception& e) {
    throw InputError(path + ": not JSON: " + e.what());
  }
  if (!j.is_object()) throw InputError(path + ": expected a JSON object of rules, got " + j.dump().substr(0, 60));
  return parse_rules(j, path);
}

Rules RuleSet::for_path(std::string_view path) const {
  Rules r = base;
  for (const auto& o : overrides)
    for (const auto& g : o.globs)
      if (glob_match(g, path)) {
        Ctx ctx;  // no problems: validated when read
        RuleSet scratch;
        apply(ctx, o.rules, "", false, r, scratch);
        break;
      }
  return r;
}

bool glob_match(std::string_view pattern, std::string_view path) {
  // Backtracking over segments for "**", over characters within one.
  if (pattern.empty()) return path.empty();
  if (pattern.substr(0, 2) == "**") {
    std::string_view rest = pattern.substr(2);
    if (!rest.empty() && rest[0] == '/') rest.remove_prefix(1);
    if (rest.empty()) return true;
    for (std::size_t k = 0;; ++k) {
      if (glob_match(rest, path.substr(k))) return true;
      k = path.find('/', k);
      if (k == std::string_view::npos) return false;
    }
  }
  if (path.empty()) return pattern == "*";
  if (pattern[0] == '*') {
    for (std::size_t k = 0; k <= path.size(); ++k) {
      if (glob_match(pattern.substr(1), path.substr(k))) return true;
      if (k < path.size() && path[k] == '/') return false;
    }
    return false;
  }
  if (pattern[0] == '?' ? path[0] != '/' : pattern[0] == path[0]) return glob_match(pattern.substr(1), path.substr(1));
  return false;
}

std::string generated_rules_schema(const std::string& committed) {
  nlohmann::ordered_json schema = nlohmann::ordered_json::parse(committed);
  const nlohmann::ordered_json top = tables::section_schema(rules_section());
  for (const auto& [k, v] : top.items()) schema[k] = v;  // the top level is the root
  schema["$defs"]["override"] = tables::section_schema(override_section());
  return schema.dump(2) + "\n";
}

std::string generated_qa_doc(const std::string& committed) {
  const auto& top = rules_section().fields;
  const auto at_top = [&top](const Field& f) {
    return std::any_of(top.begin(), top.end(), [&f](const Field& t) { return t.key == f.key; });
  };
  std::string out = tables::replace_marked(
      committed, "rules", tables::section_doc_table(rules_section(), [](const Field&) { return true; }), "docs/qa.md");
  return tables::replace_marked(
      out, "override", tables::section_doc_table(override_section(), [&](const Field& f) { return !at_top(f); }),
      "docs/qa.md");
}

}  // namespace worldsmith::qa
