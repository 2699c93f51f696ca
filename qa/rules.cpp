#include "qa/rules.h"

#include <cmath>
#include <fstream>

#include "exporters/input_file.h"
#include "exporters/json_input.h"
#include "mesh/error.h"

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

std::vector<std::string> check_names() {
  std::vector<std::string> n;
  for (const auto& c : known_checks()) n.push_back(c.name);
  return n;
}

// One object of rules (the file's top level or an override) onto `r`; every
// problem goes to `errors` with its JSON path.
void apply(const nlohmann::json& j, const std::string& at, bool top, Rules& r, std::vector<std::string>& errors) {
  if (!j.is_object()) {
    errors.push_back(at + ": expected an object of rules, got " + j.dump());
    return;
  }
  std::vector<std::string> keys = {"checks",       "max_triangles",   "max_file_triangles",      "max_boundary_loops",
                                   "min_extent_m", "max_extent_m",    "normal_length_tolerance", "weld_tolerance",
                                   "max_error_m",  "require_normals", "require_texcoords",       "terrain"};
  if (top)
    keys.insert(keys.end(), {"profile", "overrides", "$schema", "description"});
  else
    keys.insert(keys.end(), {"match", "description"});
  auto number = [&](const std::string& key, const nlohmann::json& v, double lo, bool integer) -> std::optional<double> {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo ||
        (integer && v.get<double>() != std::floor(v.get<double>()))) {
      errors.push_back(at + "/" + key + ": expected " + (integer ? "a whole number" : "a number") +
                       " >= " + nlohmann::json(lo).dump() + ", got " + v.dump());
      return std::nullopt;
    }
    return std::min(v.get<double>(), 1e18);  // a budget beyond any file: no budget
  };
  auto flag = [&](const std::string& key, const nlohmann::json& v) -> std::optional<bool> {
    if (!v.is_boolean()) {
      errors.push_back(at + "/" + key + ": expected true or false, got " + v.dump());
      return std::nullopt;
    }
    return v.get<bool>();
  };
  for (const auto& [key, v] : j.items()) {
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      const bool elsewhere = key == "match" || key == "profile" || key == "overrides" || key == "$schema";
      errors.push_back(at + "/" + key +
                       (elsewhere ? top ? ": only inside an override" : ": only at the top level"
                                  : ": unknown rule" + did_you_mean(key, keys)));
      continue;
    }
    if (key == "max_triangles") {
      if (auto n = number(key, v, 1, true)) r.mesh.max_triangles = std::size_t(*n);
    } else if (key == "max_file_triangles") {
      if (auto n = number(key, v, 1, true)) r.max_file_triangles = std::size_t(*n);
    } else if (key == "max_boundary_loops") {
      if (auto n = number(key, v, 0, true)) r.max_boundary_loops = std::size_t(*n);
    } else if (key == "min_extent_m") {
      if (auto n = number(key, v, 0, false)) r.mesh.min_extent_m = *n;
    } else if (key == "max_extent_m") {
      if (auto n = number(key, v, 0, false)) r.mesh.max_extent_m = *n;
    } else if (key == "normal_length_tolerance") {
      if (auto n = number(key, v, 0, false)) r.mesh.normal_length_tolerance = *n;
    } else if (key == "weld_tolerance") {
      if (auto n = number(key, v, 0, false)) {
        if (*n > 0.01)
          errors.push_back(at + "/weld_tolerance: expected at most 0.01 (a hundredth of the bounding box), got " +
                           v.dump());
        r.mesh.weld_tolerance = std::min(*n, 0.01);
      }
    } else if (key == "max_error_m") {
      if (auto n = number(key, v, 0, false)) r.max_error_m = *n;
    } else if (key == "require_normals") {
      if (auto b = flag(key, v)) r.mesh.require_normals = *b;
    } else if (key == "require_texcoords") {
      if (auto b = flag(key, v)) r.mesh.require_texcoords = *b;
    } else if (key == "terrain") {
      if (auto b = flag(key, v)) r.terrain = *b;
    } else if (key == "checks") {
      if (!v.is_object()) {
        errors.push_back(at + "/checks: expected an object of check names and severities, got " + v.dump());
        continue;
      }
      const auto names = check_names();
      for (const auto& [name, level] : v.items()) {
        if (std::find(names.begin(), names.end(), name) == names.end()) {
          errors.push_back(at + "/checks/" + name + ": unknown check" + did_you_mean(name, names));
          continue;
        }
        static const std::map<std::string, Severity> levels = {{"error", Severity::error},
                                                               {"warning", Severity::warning},
                                                               {"info", Severity::info},
                                                               {"off", Severity::off}};
        const auto it = level.is_string() ? levels.find(level.get<std::string>()) : levels.end();
        if (it == levels.end()) {
          errors.push_back(
              at + "/checks/" + name + ": expected \"error\", \"warning\", \"info\" or \"off\", got " + level.dump() +
              (level.is_string() ? did_you_mean(level.get<std::string>(), {"error", "warning", "info", "off"}) : ""));
          continue;
        }
        r.severity[name] = r.stated[name] = it->second;
      }
    } else if (key == "profile") {
      if (!v.is_string() || (v != "default" && v != "strict"))
        errors.push_back(at + "/profile: expected \"default\" or \"strict\", got " + v.dump());
    } else if (key == "match") {
      const bool ok = v.is_string() || (v.is_array() && !v.empty() &&
                                        std::all_of(v.begin(), v.end(), [](const auto& g) { return g.is_string(); }));
      if (!ok) errors.push_back(at + "/match: expected a path glob or a non-empty list of them, got " + v.dump());
    }  // overrides: read by the caller; $schema and description: words for editors and people
  }
  if (r.mesh.min_extent_m > r.mesh.max_extent_m) errors.push_back(at + "/min_extent_m: larger than max_extent_m");
}

}  // namespace

RuleSet parse_rules(const nlohmann::json& j, const std::string& source) {
  std::vector<std::string> errors;
  std::string name = "default";
  if (j.is_object() && j.contains("profile") && j["profile"].is_string()) name = j["profile"].get<std::string>();
  RuleSet set = profile(name == "strict" ? "strict" : "default");
  apply(j, "", true, set.base, errors);
  if (j.is_object() && j.contains("overrides")) {
    const auto& list = j["overrides"];
    if (!list.is_array())
      errors.push_back("/overrides: expected a list of {\"match\": glob, rules...}, got " + list.dump());
    else
      for (std::size_t k = 0; k < list.size(); ++k) {
        const std::string at = "/overrides/" + std::to_string(k);
        Rules scratch = set.base;
        apply(list[k], at, false, scratch, errors);
        if (!list[k].is_object() || !list[k].contains("match")) {
          errors.push_back(at + ": no \"match\" glob");
          continue;
        }
        RuleSet::Override o;
        const auto& m = list[k]["match"];
        if (m.is_string())
          o.globs = {m.get<std::string>()};
        else if (m.is_array())
          for (const auto& g : m)
            if (g.is_string()) o.globs.push_back(g.get<std::string>());
        o.rules = list[k];
        set.overrides.push_back(std::move(o));
      }
  }
  if (!errors.empty()) {
    std::string text;
    for (const auto& e : errors) text += "\n  " + source + ": " + (e.empty() || e[0] != '/' ? "/" : "") + e;
    throw InputError(source + ": " + std::to_string(errors.size()) + " problem" + (errors.size() == 1 ? "" : "s") +
                     " in the rules file:" + text);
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
        std::vector<std::string> errors;  // none: validated when read
        apply(o.rules, "", false, r, errors);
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

}  // namespace worldsmith::qa
