// QA rules: which checks run, how much each finding weighs, the thresholds,
// and overrides by path glob, as a studio's rules file states them.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "qa/mesh_checks.h"

namespace worldsmith::qa {

struct CheckInfo {
  const char* name;
  Severity severity;  // in the default profile
  const char* scope;  // "primitive", "file" or "terrain"
  const char* finds;  // one line for the docs
};
// Every check, in report order.
const std::vector<CheckInfo>& known_checks();

// The rules for one file.
struct Rules {
  MeshRules mesh;
  std::optional<std::size_t> max_boundary_loops;  // as stated; unstated: 0, and 1 for a terrain tile
  std::optional<std::size_t> max_file_triangles;
  std::optional<double> max_error_m;         // for heightmap_error when a file states no bound
  std::optional<bool> terrain;               // unstated: the file's node extras say (our terrain tiles)
  std::map<std::string, Severity> severity;  // every known check
  std::map<std::string, Severity> stated;    // the severities the rules file named
  Severity of(const std::string& check) const;
};

struct RuleSet {
  Rules base;
  struct Override {
    std::vector<std::string> globs;
    nlohmann::json rules;  // validated when read
  };
  std::vector<Override> overrides;  // later ones win
  // The rules for a file, by its path relative to the directory it was found in.
  Rules for_path(std::string_view relative_path) const;
};

// "default": fails only what breaks import or rendering; "strict": every
// finding is an error (the build's own files).
RuleSet profile(std::string_view name);

// A rules file; InputError naming the file and the JSON path otherwise.
RuleSet read_rules(const std::string& path);
RuleSet parse_rules(const nlohmann::json& j, const std::string& source);

// The committed schema/qa-rules.schema.json and docs/qa.md with their
// generated parts (the root's and $defs/override's properties; the tables
// between "<!-- fields: rules -->" or "override" and "<!-- end fields -->")
// replaced by what the rules tables say now.
std::string generated_rules_schema(const std::string& committed);
std::string generated_qa_doc(const std::string& committed);

// Path globs: `*` and `?` within a segment, `**` any number of segments.
bool glob_match(std::string_view pattern, std::string_view path);

}  // namespace worldsmith::qa
