// schema/world.schema.json against a real draft 2020-12 validator (Ajv in
// strict mode, tools/validate_schema.mjs) and against the parser: every
// example spec is valid to both, and specs the parser refuses for a reason
// the schema can express are refused by the schema too.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pipeline/spec_fields.h"
#include "test_util.h"

using namespace worldsmith;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kSource = WORLDSMITH_SOURCE_DIR;
const std::string kSchema = kSource + "/schema/world.schema.json";

std::vector<fs::path> example_specs() {
  std::vector<fs::path> specs;
  for (const auto& e : fs::recursive_directory_iterator(kSource + "/examples"))
    if (e.path().extension() == ".json" && e.path().parent_path().filename() != "qa") specs.push_back(e.path());
  std::sort(specs.begin(), specs.end());
  return specs;
}

// Ajv's verdict per file: "valid" or "invalid: <errors>".
std::map<fs::path, std::string> ajv(const std::vector<fs::path>& files) {
  const auto r = wstest::validate_schema(kSchema, files);
  std::map<fs::path, std::string> verdict;
  for (const auto& f : files)
    if (const auto v = wstest::schema_verdict(r.output, f); v.rfind("(no line", 0) != 0) verdict[f] = v;
  return verdict;
}

}  // namespace

TEST(WorldSchema, EveryExampleSpecIsValidToAjvAndToTheParser) {
  const auto specs = example_specs();
  ASSERT_GE(specs.size(), 10u);
  const auto verdict = ajv(specs);
  for (const auto& s : specs) {
    EXPECT_EQ(verdict.count(s) ? verdict.at(s) : "(no verdict: the schema may not compile)", "valid") << s;
    EXPECT_NO_THROW(pipeline::load_world_spec(s.string())) << s;
  }
}

TEST(WorldSchema, SpecsTheParserRefusesTheSchemaRefusesToo) {
  const auto dir = wstest::scratch("world-schema");
  const json base = json::parse(wstest::read_file(kSource + "/examples/default.json"));
  // Each change, as the parser's error names it.
  const std::vector<std::pair<std::string, std::function<void(json&)>>> changes = {
      {"/colour", [](json& j) { j["colour"] = 1; }},
      {"/size", [](json& j) { j["size"] = "big"; }},
      {"/spacing", [](json& j) { j["spacing"] = -1; }},
      {"/biotopes/0/noise/0/octaves", [](json& j) { j["biotopes"][0]["noise"][0]["octaves"] = 1.5; }},
      {"/biotopes/0/noise/0/type", [](json& j) { j["biotopes"][0]["noise"][0]["type"] = "perlinn"; }},
      {"/layout/type", [](json& j) { j["layout"]["type"] = "hexagons"; }},
      {"/blend/mode", [](json& j) { j["blend"]["mode"] = "sharp"; }},
      {"/blend/max_border_slope", [](json& j) { j["blend"]["max_border_slope"] = 0; }},
      {"/erosion/steps", [](json& j) { j["erosion"]["steps"] = -1; }},
      {"/erosion/stream_power", [](json& j) { j["erosion"]["stream_power"] = "fast"; }},
      {"/erosion/rain", [](json& j) { j["erosion"]["rain"] = 1; }},
      {"/water/runoff", [](json& j) { j["water"]["runoff"] = 0; }},
      {"/water/width_exponent", [](json& j) { j["water"]["width_exponent"] = 2; }},
      {"/water/sea_level", [](json& j) { j["water"]["sea_level"] = "high"; }},
      {"/water/rivers", [](json& j) { j["water"]["rivers"] = true; }},
      {"/scatter/species/0/water_distance",
       [](json& j) {
         j["scatter"]["species"][0]["water_distance"] = {-1, 5};
       }},
      {"/biotopes/2/material/talus_angle", [](json& j) { j["biotopes"][2]["material"]["talus_angle"] = 95; }},
      {"/layout/count",
       [](json& j) {
         j["layout"] = {{"type", "tile_grid"}, {"tiles", {{"plains"}}}, {"count", 4}};
       }},  // a key of another layout kind
      {"/roads/0/planner", [](json& j) { j["roads"][0]["planner"] = "dijkstra"; }},
      {"/roads/0/width", [](json& j) { j["roads"][0]["width"] = 0; }},
      {"/roads/0/max_grade", [](json& j) { j["roads"][0]["max_grade"] = 3; }},
      {"/scatter/species/0/relative_radius", [](json& j) { j["scatter"]["species"][0]["relative_radius"] = 0; }},
      {"/scatter/species/0/align", [](json& j) { j["scatter"]["species"][0]["align"] = 2; }},
      {"/scatter/species/0/spacing_other", [](json& j) { j["scatter"]["species"][0]["spacing_other"] = 1; }},
      {"/scatter/species/0", [](json& j) { j["scatter"]["species"][0]["count"] = 10; }},  // both density and count
      {"/biotopes/0/climate",
       [](json& j) {
         j["layout"] = {{"type", "climate"}};
       }},  // climate needs every biotope's
  };
  std::vector<fs::path> files;
  for (std::size_t k = 0; k < changes.size(); ++k) {
    json j = base;
    changes[k].second(j);
    files.push_back(dir / ("change" + std::to_string(k) + ".json"));
    wstest::write_file(files.back(), j.dump(2));
  }
  const auto verdict = ajv(files);
  for (std::size_t k = 0; k < changes.size(); ++k) {
    const auto& [where, change] = changes[k];
    ASSERT_TRUE(verdict.count(files[k])) << where;
    EXPECT_EQ(verdict.at(files[k]).rfind("invalid", 0), 0u) << where << ": " << verdict.at(files[k]);
    try {
      pipeline::load_world_spec(files[k].string());
      ADD_FAILURE() << where << ": the parser accepted it";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << where << ": " << e.what();
    }
  }
  fs::remove_all(dir);
}

// The schema's and the docs' section tables are generated from the parser's
// own (pipeline/spec_fields.h): `make spec-docs` writes them.
TEST(WorldSchema, CommittedSchemaAndDocsAreWhatTheSectionTablesSay) {
  const std::string schema = wstest::read_file(kSchema), doc = wstest::read_file(kSource + "/docs/world-spec.md");
  EXPECT_EQ(pipeline::generated_world_schema(schema), schema) << "run `make spec-docs`";
  EXPECT_EQ(pipeline::generated_world_spec_doc(doc), doc) << "run `make spec-docs`";
  // And the check can fail: a table row that says something else is seen.
  std::string changed = doc;
  const std::string row = "| `relative_radius` | number | m | `50` |";
  ASSERT_NE(changed.find(row), std::string::npos);
  changed.replace(changed.find(row), row.size(), "| `relative_radius` | number | m | `60` |");
  EXPECT_NE(pipeline::generated_world_spec_doc(changed), changed);
}

// Every key a table lists is one the parser reads: a spec with each of them
// set to its documented default parses, and one more key is refused.
TEST(WorldSchema, TheSpeciesTableIsWhatTheParserReads) {
  json spec = json::parse(wstest::read_file(kSource + "/examples/default.json"));
  json& species = spec["scatter"]["species"][0];
  for (const auto& f : pipeline::species_section().fields)
    if (f.schema.contains("default")) species[f.key] = json::parse(f.schema["default"].dump());
  EXPECT_NO_THROW(wstest::spec_from(spec.dump(), kSource + "/examples"));
  species["not_a_key"] = 1;
  EXPECT_THROW(wstest::spec_from(spec.dump(), kSource + "/examples"), std::exception);
}
