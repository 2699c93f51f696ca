// The QA report and rules formats against their JSON Schemas
// (schema/qa-report.schema.json, schema/qa-rules.schema.json), checked by Ajv
// (tools/validate_schema.mjs): real reports validate, changed ones do not,
// and the rules schema accepts and refuses the files `worldsmith qa` does.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "qa/rules.h"
#include "test_util.h"

using namespace worldsmith;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kSource = WORLDSMITH_SOURCE_DIR;
const std::string kCorpus = kSource + "/tests/data/gltf-corpus";
const std::string kReportSchema = kSource + "/schema/qa-report.schema.json";
const std::string kRulesSchema = kSource + "/schema/qa-rules.schema.json";
const std::string kExampleRules = kSource + "/examples/qa/studio-rules.json";

// `worldsmith qa ARGS` with its stdout (the report) in `out`; the result's
// output has only stderr.
wstest::RunResult qa_to_file(const std::string& args, const fs::path& out) {
  return wstest::shell("(" + std::string(WORLDSMITH_BINARY) + " qa " + args + " > " + out.string() + ")");
}

json read_json(const fs::path& p) { return json::parse(wstest::read_file(p)); }

// Every check of a report, with a way back to change it.
void each_check(json& report, const std::function<void(json& check, bool in_primitive)>& visit) {
  for (auto& f : report["files"]) {
    for (auto& p : f["primitives"])
      for (auto& c : p["checks"]) visit(c, true);
    for (auto& c : f["file_checks"]) visit(c, false);
  }
}

std::vector<std::string> strings(const json& a) {
  std::vector<std::string> out;
  for (const auto& v : a) out.push_back(v.get<std::string>());
  return out;
}

// Properties without a description, by JSON pointer (boolean schemas need none).
void undocumented(const json& schema, const std::string& at, std::vector<std::string>& out) {
  if (schema.is_object()) {
    for (const auto& [key, v] : schema.items()) {
      if (key == "properties" && v.is_object())
        for (const auto& [name, p] : v.items())
          if (!p.is_boolean() && !(p.is_object() && p.contains("description")))
            out.push_back(at + "/properties/" + name);
      undocumented(v, at + "/" + key, out);
    }
  } else if (schema.is_array()) {
    for (std::size_t k = 0; k < schema.size(); ++k) undocumented(schema[k], at + "/" + std::to_string(k), out);
  }
}

}  // namespace

// Both schemas compile under Ajv's strict mode and document every property;
// a schema that does not compile fails the tool (exit 2, not a verdict).
TEST(QaSchema, SchemasCompileAndDocumentEveryProperty) {
  const auto dir = wstest::scratch("qa-schema-compile");
  wstest::write_file(dir / "empty.json", "{}");
  auto r = wstest::validate_schema(kRulesSchema, {dir / "empty.json"});
  EXPECT_EQ(r.status, 0) << r.output;
  r = wstest::validate_schema(kReportSchema, {dir / "empty.json"});
  EXPECT_EQ(r.status, 1) << r.output;  // compiles, and {} is not a report
  EXPECT_NE(wstest::schema_verdict(r.output, dir / "empty.json").find("must have required property 'report'"),
            std::string::npos)
      << r.output;
  for (const auto& schema : {kReportSchema, kRulesSchema}) {
    const json s = read_json(schema);
    EXPECT_EQ(s["$schema"], "https://json-schema.org/draft/2020-12/schema") << schema;
    EXPECT_TRUE(s["$id"].is_string()) << schema;
    std::vector<std::string> missing;
    undocumented(s, "", missing);
    EXPECT_TRUE(missing.empty()) << schema << ": no description at " << json(missing).dump();
  }
  wstest::write_file(dir / "broken.schema.json",
                     R"({"$schema": "https://json-schema.org/draft/2020-12/schema", "type": "objekt"})");
  r = wstest::validate_schema((dir / "broken.schema.json").string(), {dir / "empty.json"});
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("does not compile"), std::string::npos) << r.output;
  // Strict mode: an unknown keyword is a schema error, not ignored.
  wstest::write_file(
      dir / "unknown-keyword.schema.json",
      R"({"$schema": "https://json-schema.org/draft/2020-12/schema", "type": "object", "requird": ["a"]})");
  r = wstest::validate_schema((dir / "unknown-keyword.schema.json").string(), {dir / "empty.json"});
  EXPECT_EQ(r.status, 2) << r.output;
  fs::remove_all(dir);
}

// The schemas name exactly the checks qa::known_checks() has, by scope.
TEST(QaSchema, CheckNamesAreTheKnownChecks) {
  std::vector<std::string> all, primitive, file;
  for (const auto& c : qa::known_checks()) {
    all.push_back(c.name);
    (std::string(c.scope) == "primitive" ? primitive : file).push_back(c.name);
  }
  const json report = read_json(kReportSchema);
  EXPECT_EQ(strings(report["$defs"]["checkName"]["enum"]), all);
  EXPECT_EQ(strings(report["$defs"]["primitiveCheckName"]["enum"]), primitive);
  EXPECT_EQ(strings(report["$defs"]["fileCheckName"]["enum"]), file);
  const json rules = read_json(kRulesSchema);
  for (const auto* props : {&rules["properties"], &rules["$defs"]["override"]["properties"]}) {
    std::vector<std::string> named;
    for (const auto& [name, v] : (*props)["checks"]["properties"].items()) named.push_back(name);
    auto sorted = all;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(named, sorted);  // nlohmann's objects are sorted by key
  }
}

// (a) The corpus's report (11 unreadable files: exit 2, the report still on stdout) validates.
TEST(QaSchema, CorpusReportValidates) {
  const auto dir = wstest::scratch("qa-schema-corpus");
  const auto r = qa_to_file(kCorpus + " --json -q", dir / "report.json");
  ASSERT_EQ(r.status, 2) << r.output;
  const json report = read_json(dir / "report.json");
  ASSERT_EQ(report["files"].size(), 37u);
  EXPECT_EQ(report["summary"]["unreadable"], 11);
  const auto v = wstest::validate_schema(kReportSchema, {dir / "report.json"});
  EXPECT_EQ(v.status, 0) << v.output;
  EXPECT_EQ(wstest::schema_verdict(v.output, dir / "report.json"), "valid") << v.output;
  fs::remove_all(dir);
}

// (b) The strict profile makes findings of every kind: errors and infos,
// findings with elements only, a position, a segment (to) and a value.
TEST(QaSchema, StrictReportWithFindingsValidates) {
  const auto dir = wstest::scratch("qa-schema-strict");
  wstest::write_file(dir / "strict.json", R"({"profile": "strict"})");
  const auto r = qa_to_file(kCorpus + " --json -q --rules " + (dir / "strict.json").string(), dir / "report.json");
  ASSERT_EQ(r.status, 2) << r.output;
  json report = read_json(dir / "report.json");
  std::set<std::string> failed, severities, shapes;
  each_check(report, [&](json& c, bool) {
    severities.insert(c["severity"].get<std::string>());
    if (c["passed"].get<bool>()) return;
    failed.insert(c["name"].get<std::string>());
    for (const auto& f : c["findings"]) {
      std::string shape = "elements";
      for (const char* k : {"position", "to", "value"})
        if (f.contains(k)) shape += std::string("+") + k;
      shapes.insert(shape);
    }
  });
  EXPECT_GE(failed.size(), 6u) << json(failed).dump();
  EXPECT_TRUE(failed.count("self_intersections") && failed.count("open_boundaries") && failed.count("nothing_checked"))
      << json(failed).dump();
  EXPECT_EQ(severities, (std::set<std::string>{"error", "info"}));
  for (const char* s :
       {"elements", "elements+position", "elements+value", "elements+position+value", "elements+position+to+value"})
    EXPECT_TRUE(shapes.count(s)) << s << " not in " << json(shapes).dump();
  EXPECT_FALSE(report["passed"].get<bool>());
  const auto v = wstest::validate_schema(kReportSchema, {dir / "report.json"});
  EXPECT_EQ(v.status, 0) << v.output;
  fs::remove_all(dir);
}

// A build's own QA report (qa/report.json): terrain tiles with tile_borders,
// heightmap_error and road_seams among the file checks.
TEST(QaSchema, BuildReportValidates) {
  const auto dir = wstest::scratch("qa-schema-build");
  std::string spec = wstest::plains_beside_mountains(R"({"width": 100})", 253);
  spec.insert(spec.rfind('}'), R"(, "export": {"meshes": {"tile_quads": 63, "lods": [0.2]}},
    "roads": [{"name": "west", "points": [[20, 30], [60, 120], [40, 230]], "width": 5, "shoulder": 4}])");
  wstest::write_file(dir / "w.json", spec);
  const auto r = wstest::run("build " + (dir / "w.json").string() + " -q -o " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const json report = read_json(dir / "out/qa/report.json");
  std::set<std::string> file_checks;
  for (const auto& f : report["files"])
    for (const auto& c : f["file_checks"]) file_checks.insert(c["name"].get<std::string>());
  for (const char* c : {"tile_borders", "heightmap_error", "road_seams"})
    EXPECT_TRUE(file_checks.count(c)) << c << " not in " << json(file_checks).dump();
  const auto v = wstest::validate_schema(kReportSchema, {dir / "out/qa/report.json"});
  EXPECT_EQ(v.status, 0) << v.output;
  fs::remove_all(dir);
}

// (c) A changed report is refused, each change for its reason.
TEST(QaSchema, ChangedReportsAreRejected) {
  const auto dir = wstest::scratch("qa-schema-mutated");
  wstest::write_file(dir / "strict.json", R"({"profile": "strict"})");
  ASSERT_EQ(qa_to_file(kCorpus + " --json -q --rules " + (dir / "strict.json").string(), dir / "report.json").status,
            2);
  const json original = read_json(dir / "report.json");
  // Pointers to the parts the changes need.
  json::json_pointer unreadable, readable, primitive, passed_check, failed_check, located;
  for (std::size_t k = 0; k < original["files"].size(); ++k) {
    const auto& f = original["files"][k];
    const json::json_pointer at("/files/" + std::to_string(k));
    if (!f["readable"].get<bool>() && unreadable.empty()) unreadable = at;
    if (!f["readable"].get<bool>() || f["primitives"].empty()) continue;
    if (readable.empty()) readable = at, primitive = at / "primitives" / std::size_t(0);
    for (std::size_t p = 0; p < f["primitives"].size(); ++p)
      for (std::size_t c = 0; c < f["primitives"][p]["checks"].size(); ++c) {
        const auto& check = f["primitives"][p]["checks"][c];
        const auto here = at / "primitives" / p / "checks" / c;
        if (check["passed"].get<bool>() && passed_check.empty()) passed_check = here;
        if (!check["passed"].get<bool>() && failed_check.empty()) failed_check = here;
        if (!check["passed"].get<bool>() && located.empty() && check["findings"][0].contains("position"))
          located = here / "findings" / std::size_t(0);
      }
  }
  ASSERT_FALSE(unreadable.empty() || readable.empty() || passed_check.empty() || failed_check.empty() ||
               located.empty());

  // Each change, and a piece of the validator's complaint.
  const std::vector<std::tuple<std::string, std::function<void(json&)>, std::string>> changes = {
      {"unknown-top-key", [](json& j) { j["extra"] = 1; }, "must NOT have additional properties (\"extra\")"},
      {"old-version", [](json& j) { j["report"] = "worldsmith-qa/1"; }, "/report must be equal to constant"},
      {"fatal-severity", [&](json& j) { j[passed_check / "severity"] = "fatal"; },
       "/severity must be equal to one of the allowed values"},
      {"off-severity", [&](json& j) { j[failed_check / "severity"] = "off"; },
       "/severity must be equal to one of the allowed values"},
      {"unknown-check", [&](json& j) { j[passed_check / "name"] = "no_such_check"; },
       "/name must be equal to one of the allowed values"},
      {"file-check-on-a-primitive", [&](json& j) { j[passed_check / "name"] = "images"; },
       "/name must be equal to one of the allowed values"},
      {"unknown-check-key", [&](json& j) { j[passed_check / "hint"] = "x"; }, "(\"hint\")"},
      {"count-as-string", [&](json& j) { j[failed_check / "count"] = "3"; }, "/count must be integer"},
      {"passed-with-findings",
       [&](json& j) {
         j[passed_check / "findings"] = json::array({{{"elements", json::array()}}});
       },
       "must match \"then\" schema"},
      {"failed-without-findings", [&](json& j) { j[failed_check].erase("findings"); },
       "must have required property 'findings'"},
      {"too-many-findings",
       [&](json& j) {
         j[failed_check / "findings"] = json::array();
         for (int k = 0; k < 21; ++k) j[failed_check / "findings"].push_back({{"elements", {k}}});
       },
       "must NOT have more than 20 items"},
      {"unknown-finding-key",
       [&](json& j) {
         j[located / "normal"] = {0, 1, 0};
       },
       "(\"normal\")"},
      {"short-position",
       [&](json& j) {
         j[located / "position"] = {1.0, 2.0};
       },
       "/position must NOT have fewer than 3 items"},
      {"null-position", [&](json& j) { j[located / "position"][0] = nullptr; }, "/position/0 must be number"},
      {"negative-element", [&](json& j) { j[located / "elements"] = {-1}; }, "/elements/0 must be >= 0"},
      {"no-mode", [&](json& j) { j[primitive].erase("mode"); }, "must have required property 'mode'"},
      {"unknown-error-name", [&](json& j) { j[readable / "errors" / "windng"] = 1; }, "property name \"windng\""},
      {"unreadable-with-bounds",
       [&](json& j) {
         j[unreadable / "bounds"] = {{"min", {0, 0, 0}}, {"max", {1, 1, 1}}};
       },
       "/bounds boolean schema is false"},
      {"readable-with-reason", [&](json& j) { j[readable / "reason"] = "why"; }, "/reason boolean schema is false"},
      {"unreadable-without-reason", [&](json& j) { j[unreadable].erase("reason"); },
       "must have required property 'reason'"},
      {"unreadable-passed", [&](json& j) { j[unreadable / "passed"] = true; }, "/passed must be equal to constant"},
      {"summary-without-unreadable", [](json& j) { j["summary"].erase("unreadable"); },
       "must have required property 'unreadable'"},
  };
  std::vector<fs::path> files = {dir / "unchanged.json"};
  wstest::write_file(files[0], original.dump());
  for (const auto& [name, change, why] : changes) {
    json j = original;
    change(j);
    files.push_back(dir / (name + ".json"));
    wstest::write_file(files.back(), j.dump());
  }
  const auto v = wstest::validate_schema(kReportSchema, files);
  EXPECT_EQ(v.status, 1) << v.output;
  EXPECT_EQ(wstest::schema_verdict(v.output, files[0]), "valid") << v.output;
  for (std::size_t k = 0; k < changes.size(); ++k) {
    const std::string line = wstest::schema_verdict(v.output, files[k + 1]);
    EXPECT_EQ(line.rfind("invalid: ", 0), 0u) << std::get<0>(changes[k]) << ": " << line;
    EXPECT_NE(line.find(std::get<2>(changes[k])), std::string::npos) << std::get<0>(changes[k]) << ": " << line;
  }
  fs::remove_all(dir);
}

// (d) The example rules file is valid and `worldsmith qa` takes it, on the
// corpus and on a pack laid out as it expects (each override applied).
TEST(QaSchema, ExampleRulesValidateAndTheCommandAcceptsThem) {
  auto v = wstest::validate_schema(kRulesSchema, {kExampleRules});
  EXPECT_EQ(v.status, 0) << v.output;
  auto r = wstest::run("qa " + kCorpus + "/valid --rules " + kExampleRules + " -q");
  EXPECT_TRUE(r.status == 0 || r.status == 1) << r.status << "\n" << r.output;

  const auto dir = wstest::scratch("qa-schema-example");
  const std::vector<std::pair<std::string, std::string>> pack = {{"Box.glb", "props/crates/Box.glb"},
                                                                 {"Duck.glb", "foliage/Duck.glb"},
                                                                 {"BoxVertexColors.glb", "terrain/tile_0_0.glb"},
                                                                 {"RiggedSimple.glb", "characters/RiggedSimple.glb"},
                                                                 {"BoxTextured.glb", "misc/BoxTextured.glb"}};
  for (const auto& [from, to] : pack) {
    fs::create_directories((dir / "assets" / to).parent_path());
    fs::copy_file(kCorpus + "/valid/" + from, dir / "assets" / to);
  }
  r = qa_to_file((dir / "assets").string() + " --rules " + kExampleRules + " --json -q", dir / "report.json");
  ASSERT_TRUE(r.status == 0 || r.status == 1) << r.status << "\n" << r.output;
  v = wstest::validate_schema(kReportSchema, {dir / "report.json"});
  EXPECT_EQ(v.status, 0) << v.output;
  const json report = read_json(dir / "report.json");
  auto severity = [&](const std::string& file, const std::string& check) -> std::string {
    for (const auto& f : report["files"])
      if (f["path"].get<std::string>().ends_with(file))
        for (const auto& p : f["primitives"])
          for (const auto& c : p["checks"])
            if (c["name"] == check) return c["severity"].get<std::string>();
    return "(absent)";
  };
  EXPECT_EQ(severity("props/crates/Box.glb", "self_intersections"), "error");
  EXPECT_EQ(severity("props/crates/Box.glb", "open_boundaries"), "error");
  EXPECT_EQ(severity("foliage/Duck.glb", "self_intersections"), "info");    // a warning in the default profile
  EXPECT_EQ(severity("foliage/Duck.glb", "open_boundaries"), "(absent)");   // off
  EXPECT_EQ(severity("terrain/tile_0_0.glb", "open_boundaries"), "error");  // terrain: true
  EXPECT_EQ(severity("characters/RiggedSimple.glb", "skin"), "error");
  EXPECT_EQ(severity("misc/BoxTextured.glb", "self_intersections"), "warning");  // no override
  fs::remove_all(dir);
}

// (e) Rules files the command refuses (exit 2) the schema refuses too, and
// the edge cases it takes the schema takes.
TEST(QaSchema, RulesSchemaAgreesWithTheCommand) {
  const auto dir = wstest::scratch("qa-schema-rules");
  const std::string box = kCorpus + "/valid/Box.glb";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"unknown-rule", R"({"max_triangels": 5})"},
      {"unknown-severity", R"({"checks": {"normals": "fatal"}})"},
      {"unknown-check", R"({"checks": {"windng": "error"}})"},
      {"checks-not-an-object", R"({"checks": "strict"})"},
      {"zero-budget", R"({"max_triangles": 0})"},
      {"fractional-budget", R"({"max_file_triangles": 2.5})"},
      {"negative-loops", R"({"max_boundary_loops": -1})"},
      {"tolerance-as-string", R"({"weld_tolerance": "1e-6"})"},
      {"negative-extent", R"({"min_extent_m": -1})"},
      {"flag-as-number", R"({"require_normals": 1})"},
      {"unknown-profile", R"({"profile": "lenient"})"},
      {"overrides-not-a-list", R"({"overrides": {"match": "props/**"}})"},
      {"override-without-match", R"({"overrides": [{"checks": {}}]})"},
      {"empty-match-list", R"({"overrides": [{"match": []}]})"},
      {"match-not-a-string", R"({"overrides": [{"match": ["props/**", 3]}]})"},
      {"bad-rule-in-an-override", R"({"overrides": [{"match": "props/**", "checks": {"skin": "fatal"}}]})"},
      {"not-an-object", R"(["props/**"])"},
  };
  const std::vector<std::pair<std::string, std::string>> good = {
      {"empty", "{}"},
      {"strict-edges",
       R"({"profile": "strict", "max_boundary_loops": 0, "weld_tolerance": 0, "max_triangles": 1.0, "max_error_m": 0})"},
      {"every-severity",
       R"({"checks": {"road_seams": "off", "primitive_mode": "warning", "winding": "error", "scale": "info"}})"},
      {"overrides",
       R"({"$schema": "x", "description": "y", "overrides": [{"match": ["a/**", "b/*.glb"], "description": "z", "terrain": false, "checks": {}}, {"match": "c/?.glb"}]})"},
      {"extents",
       R"({"min_extent_m": 0, "max_extent_m": 0, "normal_length_tolerance": 0.5, "require_texcoords": true})"},
  };
  std::vector<fs::path> bad_files, good_files;
  for (const auto& [name, text] : bad)
    wstest::write_file(bad_files.emplace_back(dir / ("bad-" + name + ".json")), text);
  for (const auto& [name, text] : good)
    wstest::write_file(good_files.emplace_back(dir / ("good-" + name + ".json")), text);

  auto v = wstest::validate_schema(kRulesSchema, bad_files);
  EXPECT_EQ(v.status, 1) << v.output;
  for (const auto& f : bad_files) {
    EXPECT_EQ(wstest::schema_verdict(v.output, f).rfind("invalid: ", 0), 0u)
        << f << ": " << wstest::schema_verdict(v.output, f);
    const auto r = wstest::run("qa " + box + " -q --rules " + f.string());
    EXPECT_EQ(r.status, 2) << f << "\n" << r.output;
  }
  v = wstest::validate_schema(kRulesSchema, good_files);
  EXPECT_EQ(v.status, 0) << v.output;
  for (const auto& f : good_files) {
    const auto r = wstest::run("qa " + box + " -q --rules " + f.string());
    EXPECT_TRUE(r.status == 0 || r.status == 1) << f << " " << r.status << "\n" << r.output;
  }
  // The one rule the schema cannot state: min_extent_m <= max_extent_m.
  wstest::write_file(dir / "extents-crossed.json", R"({"min_extent_m": 2, "max_extent_m": 1})");
  EXPECT_EQ(wstest::validate_schema(kRulesSchema, {dir / "extents-crossed.json"}).status, 0);
  EXPECT_EQ(wstest::run("qa " + box + " -q --rules " + (dir / "extents-crossed.json").string()).status, 2);
  fs::remove_all(dir);
}

// Keys of the other level (a top-level match; an override's profile,
// overrides or $schema) are refused by the command as by the schema.
TEST(QaSchema, KeysOfTheOtherLevelAreRefusedByTheCommand) {
  const auto dir = wstest::scratch("qa-schema-levels");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"match-at-the-top", R"({"match": "props/**"})"},
      {"profile-in-an-override", R"({"overrides": [{"match": "props/**", "profile": "strict"}]})"},
      {"overrides-in-an-override", R"({"overrides": [{"match": "props/**", "overrides": []}]})"},
      {"schema-in-an-override", R"({"overrides": [{"match": "props/**", "$schema": "x"}]})"},
  };
  for (const auto& [name, text] : cases) {
    const auto f = dir / (name + ".json");
    wstest::write_file(f, text);
    EXPECT_EQ(wstest::validate_schema(kRulesSchema, {f}).status, 1) << name;
    EXPECT_EQ(wstest::run("qa " + kCorpus + "/valid/Box.glb -q --rules " + f.string()).status, 2) << name;
  }
  fs::remove_all(dir);
}

// A vertex with a NaN position and a normal of length 2: the normals finding
// is located by the vertex id alone, so the report holds only numbers.
TEST(QaSchema, ReportOfNonFinitePositionsValidates) {
  const auto dir = wstest::scratch("qa-schema-nan");
  const float nan = std::nanf("");
  const float pos[] = {0, 0, 0, 1, 0, 0, 0, 0, 1, nan, 0, 0}, nrm[] = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 2, 0};
  const std::uint16_t idx[] = {0, 2, 1, 0};
  std::string bin(reinterpret_cast<const char*>(pos), sizeof pos);
  bin.append(reinterpret_cast<const char*>(nrm), sizeof nrm).append(reinterpret_cast<const char*>(idx), sizeof idx);
  const json gltf = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}, {"indices", 2}}}}}}},
      {"buffers",
       {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + wstest::base64(bin)}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
        {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 48}},
        {{"buffer", 0}, {"byteOffset", 96}, {"byteLength", 6}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", 4},
         {"type", "VEC3"},
         {"min", {0, 0, 0}},
         {"max", {1, 0, 1}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
        {{"bufferView", 2}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}}}};
  wstest::write_file(dir / "nan.gltf", gltf.dump());
  const auto r = qa_to_file((dir / "nan.gltf").string() + " --json -q", dir / "report.json");
  ASSERT_EQ(r.status, 1) << r.output;  // finite_positions and normals are errors
  const auto v = wstest::validate_schema(kReportSchema, {dir / "report.json"});
  EXPECT_EQ(v.status, 0) << v.output;
  fs::remove_all(dir);
}

// The rules schema's properties and the rules tables in docs/qa.md are
// generated from the reader's own tables (qa/rules.cpp): `make spec-docs`
// writes them.
TEST(QaSchema, CommittedRulesSchemaAndDocsAreWhatTheRulesTablesSay) {
  const std::string schema = wstest::read_file(kRulesSchema), doc = wstest::read_file(kSource + "/docs/qa.md");
  EXPECT_EQ(qa::generated_rules_schema(schema), schema) << "run `make spec-docs`";
  EXPECT_EQ(qa::generated_qa_doc(doc), doc) << "run `make spec-docs`";
  // And the check can fail: a row that says something else is seen.
  std::string changed = doc;
  const std::string row = "| `normal_length_tolerance` | number | — | `0.01` |";
  ASSERT_NE(changed.find(row), std::string::npos);
  changed.replace(changed.find(row), row.size(), "| `normal_length_tolerance` | number | — | `0.02` |");
  EXPECT_NE(qa::generated_qa_doc(changed), changed);
}

// Every default the schema states is one the command takes, at the top and in an override.
TEST(QaSchema, TheRulesTablesAreWhatTheCommandReads) {
  const json schema = read_json(kRulesSchema);
  json rules = json::object(), override = {{"match", "a/**"}};
  for (const auto& [key, p] : schema["properties"].items())
    if (p.contains("default")) rules[key] = p["default"];
  for (const auto& [key, p] : schema["$defs"]["override"]["properties"].items())
    if (p.contains("default")) override[key] = p["default"];
  EXPECT_GE(rules.size(), 7u);
  rules["overrides"] = json::array({override});
  EXPECT_NO_THROW(qa::parse_rules(rules, "rules.json")) << rules.dump();
  rules["not_a_rule"] = 1;
  EXPECT_THROW(qa::parse_rules(rules, "rules.json"), InputError);
}

// Each problem of a rules file is named by its JSON path, all at once.
TEST(QaSchema, RulesProblemsAreNamedByTheirPath) {
  const json rules = json::parse(
      R"({"match": "x", "max_file_triangles": 2.5, "overrides": [{"match": "a", "profile": "strict", "weld_tolerance": 0.5}, 3]})");
  std::string message;
  try {
    qa::parse_rules(rules, "rules.json");
  } catch (const InputError& e) {
    message = e.what();
  }
  for (const char* want :
       {"rules.json: 6 problems in the rules file:", "\n  rules.json: /match: only inside an override",
        "\n  rules.json: /max_file_triangles: expected a whole number >= 1.0, got 2.5",
        "\n  rules.json: /overrides/0/profile: only at the top level",
        "\n  rules.json: /overrides/0/weld_tolerance: expected at most 0.01 (a hundredth of the "
        "bounding box), got 0.5",
        "\n  rules.json: /overrides/1: expected an object of rules, got 3",
        "\n  rules.json: /overrides/1: no \"match\" glob"})
    EXPECT_NE(message.find(want), std::string::npos) << want << "\n" << message;
}
