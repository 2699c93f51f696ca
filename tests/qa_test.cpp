// Mesh QA: fixtures with one known defect each are found by exactly the
// intended check; clean files pass; unreadable files are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "exporters/gltf.h"
#include "exporters/png.h"
#include "mesh/error.h"
#include "qa/qa.h"
#include "test_util.h"

using namespace worldsmith;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// An n x n quad grid in glTF axes (x east, y up, z south) at (x0, z0), 1 m
// cells, gently sloped, normals up, UVs 0..1; counter-clockwise seen from +y.
exporters::Node grid(const std::string& name, double x0, double z0, int n = 4) {
  exporters::Node node;
  node.name = name;
  node.translation = {x0, 0.0, z0};
  auto& p = node.mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      p.positions.insert(p.positions.end(), {float(i), float(0.1 * (x0 + i)), float(j)});
      p.normals.insert(p.normals.end(), {0.0f, 1.0f, 0.0f});
      p.texcoords.insert(p.texcoords.end(), {float(i) / float(n), float(j) / float(n)});
    }
  auto at = [&](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      // Seen from +y with z south, (i, j) -> (i, j + 1) -> (i + 1, j) is counter-clockwise.
      p.indices.insert(p.indices.end(), {at(i, j), at(i, j + 1), at(i + 1, j)});
      p.indices.insert(p.indices.end(), {at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)});
    }
  return node;
}

std::string glb(const std::vector<exporters::Node>& nodes) {
  std::vector<exporters::EncodedPrimitive> encoded;
  for (const auto& n : nodes) encoded.push_back(exporters::encode_primitive(n.mesh, n.draco));
  return exporters::assemble_glb(nodes, encoded, "m", "test");
}

// The build's rules for a terrain tile set: every finding an error, normals and UVs required, one outline per tile.
qa::Rules tile_rules() {
  qa::Rules r = qa::profile("strict").base;
  r.mesh.require_normals = r.mesh.require_texcoords = true;
  r.terrain = true;
  return r;
}

std::set<std::string> failed(const std::string& bytes, const qa::Rules& rules = tile_rules()) {
  std::set<std::string> names;
  const auto report = qa::check_file(bytes, "fixture.glb", ".", rules);
  for (const auto* c : report.failed()) names.insert(c->name);
  return names;
}

}  // namespace

TEST(Qa, CleanTilesPass) {
  EXPECT_EQ(failed(glb({grid("a", 0, 0), grid("b", 4, 0), grid("c", 0, 4)})), std::set<std::string>{});
}

TEST(Qa, FlippedTriangleIsAWindingDefect) {
  auto g = grid("a", 0, 0);
  std::swap(g.mesh.indices[6 * 5 + 1], g.mesh.indices[6 * 5 + 2]);  // one interior triangle reversed
  EXPECT_EQ(failed(glb({g})), std::set<std::string>{"winding"});
}

TEST(Qa, TJunctionBetweenTilesIsATileBorderDefect) {
  // Tile b is 8 x 8 half-metre cells: on the shared side it has a vertex every
  // 0.5 m, tile a only every metre.
  auto b = grid("b", 4, 0, 8);
  for (std::size_t v = 0; v < b.mesh.positions.size(); v += 3) {
    b.mesh.positions[v] *= 0.5f, b.mesh.positions[v + 2] *= 0.5f;
    b.mesh.positions[v + 1] = float(0.1 * (4 + b.mesh.positions[v]));
  }
  EXPECT_EQ(failed(glb({grid("a", 0, 0), b})), std::set<std::string>{"tile_borders"});
}

TEST(Qa, CrossingTrianglesAreASelfIntersection) {
  exporters::Node n;
  n.name = "crossing";
  auto& p = n.mesh;
  p.positions = {0, 0,  0,  2, 0, 0,  1, 0,    -2,  // flat, facing +y
                 1, -1, -1, 1, 1, -1, 1, 0.0f, 1};  // vertical, piercing the first
  p.normals = {0, 1, 0, 0, 1, 0, 0, 1, 0, -1, 0, 0, -1, 0, 0, -1, 0, 0};
  p.texcoords = std::vector<float>(12, 0.5f);
  p.indices = {0, 1, 2, 3, 5, 4};
  auto rules = tile_rules();
  rules.max_boundary_loops = 2;  // two separate triangles: two loops, allowed here
  EXPECT_EQ(failed(glb({n}), rules), std::set<std::string>{"self_intersections"});
}

TEST(Qa, NanPositionIsFound) {
  auto g = grid("a", 0, 0);
  g.mesh.positions.insert(g.mesh.positions.end(), {std::nanf(""), 0.0f, 0.0f});  // an extra vertex, unused
  g.mesh.normals.insert(g.mesh.normals.end(), {0.0f, 1.0f, 0.0f});
  g.mesh.texcoords.insert(g.mesh.texcoords.end(), {0.0f, 0.0f});
  EXPECT_EQ(failed(glb({g})), std::set<std::string>{"finite_positions"});
}

TEST(Qa, IndexOutOfRangeIsFound) {
  auto g = grid("a", 0, 0);
  g.mesh.indices.insert(g.mesh.indices.end(), {0, 1, 999});  // an extra triangle past the 25 vertices
  EXPECT_EQ(failed(glb({g})), std::set<std::string>{"indices"});
}

TEST(Qa, TruncatedGlbIsUnreadable) {
  const std::string bytes = glb({grid("a", 0, 0)});
  for (std::size_t cut : {std::size_t(0), std::size_t(11), std::size_t(30), bytes.size() / 2, bytes.size() - 1})
    EXPECT_THROW(qa::check_file(bytes.substr(0, cut), "cut.glb", ".", tile_rules()), InputError) << cut;
}

TEST(Qa, DracoStreamCutShortIsAStructureDefect) {
  auto g = grid("a", 0, 0);
  g.draco = exporters::DracoSettings{};
  std::string bytes = glb({g});
  EXPECT_EQ(failed(bytes), std::set<std::string>{});
  // Halve the Draco buffer view's length in the JSON chunk (same length text, padded).
  std::uint32_t json_length;
  std::memcpy(&json_length, bytes.data() + 12, 4);
  json j = json::parse(bytes.substr(20, json_length));
  const int view = j["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["bufferView"];
  j["bufferViews"][view]["byteLength"] = j["bufferViews"][view]["byteLength"].get<int>() / 2;
  std::string text = j.dump();
  ASSERT_LE(text.size(), json_length);
  text.resize(json_length, ' ');
  bytes.replace(20, json_length, text);
  const auto report = qa::check_file(bytes, "cut-draco.glb", ".", tile_rules());
  ASSERT_EQ(report.failed().size(), 2u);
  EXPECT_EQ(report.failed()[0]->name, "structure");
  EXPECT_EQ(report.failed()[1]->name, "nothing_checked");  // its only primitive could not be read
  EXPECT_NE(report.failed()[0]->summary.find("Draco stream does not decode"), std::string::npos)
      << report.failed()[0]->summary;
}

TEST(Qa, CommandTableReportsAndExitCodes) {
  const auto dir = wstest::scratch("qa-cli");
  auto g = grid("a", 0, 0);
  wstest::write_file(dir / "in/clean.glb", glb({g, grid("b", 4, 0)}));
  std::swap(g.mesh.indices[1], g.mesh.indices[2]);
  wstest::write_file(dir / "in/sub/flipped.glb", glb({g}));
  auto r = wstest::run("qa " + (dir / "in/clean.glb").string() + " -q");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("PASS"), std::string::npos);
  // A flipped triangle is a warning by default: reported, not failed.
  r = wstest::run("qa " + (dir / "in").string() + " -q -o " + (dir / "report").string() + " --junit " +
                  (dir / "junit.xml").string());
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("WARN"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warnings: non_manifold_vertices (2), normal_orientation (1), winding (1)"),
            std::string::npos)
      << r.output;
  const json report = json::parse(wstest::read_file(dir / "report/report.json"));
  EXPECT_EQ(report["files"].size(), 2u);
  EXPECT_TRUE(report["passed"].get<bool>());
  EXPECT_EQ(report["files"][1]["warnings"]["winding"], 1);
  const std::string html = wstest::read_file(dir / "report/report.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("winding"), std::string::npos);
  EXPECT_NE(wstest::read_file(dir / "junit.xml")
                .find("<testcase classname=\"" + (dir / "in/sub").string() + "\" name=\"flipped.glb\">"),
            std::string::npos);
  // The studio's rules make it an error under sub/.
  wstest::write_file(dir / "rules.json", R"({"overrides": [{"match": "sub/**", "checks": {"winding": "error"}}]})");
  r = wstest::run("qa " + (dir / "in").string() + " --json -q --rules " + (dir / "rules.json").string());
  EXPECT_EQ(r.status, 1) << r.output;
  const json j = json::parse(r.output);
  EXPECT_FALSE(j["passed"].get<bool>());
  EXPECT_TRUE(j["files"][0]["passed"].get<bool>());
  EXPECT_EQ(j["files"][1]["errors"]["winding"], 1);
  // Unreadable input: named, the rest still checked and reported, then exit 2.
  wstest::write_file(dir / "in/cut.glb", glb({grid("a", 0, 0)}).substr(0, 40));
  r = wstest::run("qa " + (dir / "in").string() + " -q -o " + (dir / "bad-report").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("UNREADABLE"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cut.glb: truncated GLB"), std::string::npos) << r.output;
  const json bad = json::parse(wstest::read_file(dir / "bad-report/report.json"));
  ASSERT_EQ(bad["files"].size(), 3u);
  EXPECT_TRUE(bad["files"][0]["passed"].get<bool>());  // in/clean.glb, in/cut.glb, in/sub/flipped.glb
  EXPECT_FALSE(bad["files"][1]["readable"].get<bool>());
  r = wstest::run("qa " + (dir / "missing.glb").string());
  EXPECT_EQ(r.status, 2);
  // A bad rules file: exit 2 before anything is read or written.
  wstest::write_file(
      dir / "rules.json",
      R"({"max_triangels": 5, "checks": {"windng": "error", "normals": "fatal"}, "overrides": [{"checks": {}}]})");
  r = wstest::run("qa " + (dir / "in").string() + " --rules " + (dir / "rules.json").string() + " -o " +
                  (dir / "never").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("/max_triangels: unknown rule (did you mean \"max_triangles\"?)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("/checks/windng: unknown check (did you mean \"winding\"?)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/checks/normals: expected \"error\", \"warning\", \"info\" or \"off\", got \"fatal\""),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("/overrides/0: no \"match\" glob"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "never"));
  wstest::write_file(dir / "rules.json", R"({"max_triangles": 5})");
  r = wstest::run("qa " + (dir / "in/clean.glb").string() + " -q --rules " + (dir / "rules.json").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("error triangle_budget in mesh 'a' at node a: 32 triangles (budget 5)"), std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(Qa, HeightmapErrorOfAMeshedImageIsMeasured) {
  const auto dir = wstest::scratch("qa-heightmap");
  std::vector<std::uint16_t> v(129 * 129);
  for (int row = 0; row < 129; ++row)
    for (int i = 0; i < 129; ++i)
      v[std::size_t(row) * 129 + std::size_t(i)] =
          std::uint16_t(30000 + 20000 * std::sin(i * 0.07) * std::cos(row * 0.05));
  const auto png = exporters::encode_png_gray16(129, 129, v);
  wstest::write_file(dir / "h.png", std::string(png.begin(), png.end()));
  ASSERT_EQ(wstest::run("mesh " + (dir / "h.png").string() + " --z-range 0 100 --max-error 0.2 --tile 64 -q -o " +
                        (dir / "m.glb").string())
                .status,
            0);
  auto r = wstest::run("qa " + (dir / "m.glb").string() + " --heightmap " + (dir / "h.png").string() +
                       " --z-range 0 100 --json -q");
  EXPECT_EQ(r.status, 0) << r.output;
  const json j = json::parse(r.output);
  bool measured = false;
  for (const auto& c : j["files"][0]["file_checks"])
    if (c["name"] == "heightmap_error")
      measured = c["passed"].get<bool>() && c["summary"].get<std::string>().find("bound 0.2") != std::string::npos;
  EXPECT_TRUE(measured) << r.output;
  // Against a different heightmap (the range doubled) the bound is broken.
  r = wstest::run("qa " + (dir / "m.glb").string() + " --heightmap " + (dir / "h.png").string() +
                  " --z-range 0 200 -q");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("heightmap_error"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

// KHR_mesh_quantization: integer positions (here unsigned shorts in
// centimetres, scaled by the node) and normalised byte normals read right.
TEST(Qa, QuantizedAccessorsAreRead) {
  std::string bin;
  auto put16 = [&](std::uint16_t v) { bin.append(reinterpret_cast<const char*>(&v), 2); };
  const std::uint16_t pos[] = {0, 0, 0, 100, 0, 0, 0, 0, 100, 100, 0, 100};            // a 1 m square, y up, in cm
  for (auto v : pos) put16(v);                                                         // 24 bytes, strided to 32 below
  const std::int8_t nrm[] = {0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0, 0};  // VEC3 padded to 4 bytes
  bin.append(reinterpret_cast<const char*>(nrm), sizeof nrm);                          // 16 bytes
  const std::uint16_t idx[] = {0, 2, 1, 1, 2, 3};
  for (auto v : idx) put16(v);  // 12 bytes
  const json j = {{"asset", {{"version", "2.0"}}},
                  {"extensionsUsed", {"KHR_mesh_quantization"}},
                  {"extensionsRequired", {"KHR_mesh_quantization"}},
                  {"scene", 0},
                  {"scenes", {{{"nodes", {0}}}}},
                  {"nodes", {{{"mesh", 0}, {"scale", {0.01, 0.01, 0.01}}, {"name", "q"}}}},
                  {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}}}, {"indices", 2}}}}}}},
                  {"accessors",
                   {{{"bufferView", 0},
                     {"componentType", 5123},
                     {"count", 4},
                     {"type", "VEC3"},
                     {"min", {0, 0, 0}},
                     {"max", {100, 0, 100}}},
                    {{"bufferView", 1}, {"componentType", 5120}, {"normalized", true}, {"count", 4}, {"type", "VEC3"}},
                    {{"bufferView", 2}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}}}},
                  {"bufferViews",
                   {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 32}, {"byteStride", 8}},
                    {{"buffer", 0}, {"byteOffset", 32}, {"byteLength", 16}, {"byteStride", 4}},
                    {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 12}}}},
                  {"buffers", {{{"byteLength", 60}}}}};
  // The positions' view has a stride of 8 (6 bytes of data, padded): rewrite them so.
  std::string strided;
  for (int v = 0; v < 4; ++v) strided += bin.substr(std::size_t(v) * 6, 6) + std::string(2, '\0');
  bin = strided + bin.substr(24);
  const std::string glb = wstest::glb_of(j.dump(), bin);

  const auto prims = exporters::read_gltf(glb, "q.glb", ".");
  ASSERT_EQ(prims.size(), 1u);
  EXPECT_TRUE(prims[0].defects.empty()) << prims[0].defects.front();
  EXPECT_EQ(prims[0].data.positions[3], 100.0f);
  EXPECT_EQ(prims[0].data.positions[11], 100.0f);
  EXPECT_NEAR(prims[0].data.normals[1], 1.0f, 1e-6);
  EXPECT_EQ(prims[0].to_world[0], 0.01);
  auto rules = qa::profile("strict").base;
  rules.max_boundary_loops = 1;
  const auto report = qa::check_file(glb, "q.glb", ".", rules);
  for (const auto* c : report.failed()) ADD_FAILURE() << c->name << ": " << c->summary;
  const auto checked = std::find_if(report.file_checks.begin(), report.file_checks.end(),
                                    [](const auto& c) { return c.name == "nothing_checked"; });
  ASSERT_NE(checked, report.file_checks.end());
  EXPECT_EQ(checked->summary, "2 triangles checked");
}

// docs/qa.md lists every check with its default severity, scope and what it finds, as the code has them.
TEST(Qa, DocsListEveryCheckAsTheCodeHasIt) {
  const std::string docs = wstest::read_file(WORLDSMITH_SOURCE_DIR "/docs/qa.md");
  std::size_t rows = 0;
  for (const auto& c : qa::known_checks()) {
    const std::string row =
        std::string("| `") + c.name + "` | " + qa::severity_name(c.severity) + " | " + c.scope + " | " + c.finds + " |";
    EXPECT_NE(docs.find(row), std::string::npos) << row;
    rows += docs.find(row) != std::string::npos;
  }
  // ... and no other row in that table.
  const auto begin = docs.find("| check | default | scope | finds |"), end = docs.find("\n\n", begin);
  std::size_t listed = 0;
  for (std::size_t at = docs.find("\n| `", begin); at < end; at = docs.find("\n| `", at + 1)) ++listed;
  EXPECT_EQ(rows, qa::known_checks().size());
  EXPECT_EQ(listed, rows);
}
