// Generated glTF files with one defect (or one legal feature) each: the
// verdict and the finding are exactly the intended ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>

#include "mesh/error.h"
#include "qa/mesh_checks.h"
#include "qa/qa.h"
#include "test_util.h"

using namespace worldsmith;
using nlohmann::json;

namespace {

// A .gltf with one embedded buffer; accessors appended as typed arrays.
struct Gltf {
  json j = {{"asset", {{"version", "2.0"}}}, {"scene", 0},
            {"scenes", {{{"nodes", {0}}}}},  {"nodes", {{{"mesh", 0}, {"name", "n"}}}},
            {"accessors", json::array()},    {"bufferViews", json::array()}};
  std::string bin;
  template <class T>
  int add(const std::vector<T>& values, const char* type, int component_type, bool with_bounds = false,
          int components = 1) {
    while (bin.size() % 4) bin += '\0';
    const std::size_t offset = bin.size();
    bin.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", values.size() * sizeof(T)}});
    json a = {{"bufferView", j["bufferViews"].size() - 1},
              {"componentType", component_type},
              {"count", values.size() / std::size_t(components)},
              {"type", type}};
    if (with_bounds) {
      std::vector<double> lo(std::size_t(components), 1e300), hi(std::size_t(components), -1e300);
      for (std::size_t k = 0; k < values.size(); ++k)
        lo[k % std::size_t(components)] = std::min(lo[k % std::size_t(components)], double(values[k])),
               hi[k % std::size_t(components)] = std::max(hi[k % std::size_t(components)], double(values[k]));
      a["min"] = lo, a["max"] = hi;
    }
    j["accessors"].push_back(a);
    return int(j["accessors"].size() - 1);
  }
  int vec3(const std::vector<float>& v, bool bounds = false) { return add(v, "VEC3", 5126, bounds, 3); }
  int vec4(const std::vector<float>& v) { return add(v, "VEC4", 5126, false, 4); }
  int indices(const std::vector<std::uint16_t>& v) { return add(v, "SCALAR", 5123); }
  std::string text() const {
    json out = j;
    if (!bin.empty())
      out["buffers"] = {
          {{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + wstest::base64(bin)}}};
    return out.dump();
  }
};

// One mesh of the given primitives, as glTF JSON.
json mesh_of(std::vector<json> primitives, const std::string& name = "") {
  json m = {{"primitives", primitives}};
  if (!name.empty()) m["name"] = name;
  return m;
}
json attributes(std::initializer_list<std::pair<const char*, int>> list) {
  json a = json::object();
  for (const auto& [k, v] : list) a[k] = v;
  return a;
}

// A closed unit tetrahedron, outward winding, with per-face (split) vertices and normals.
struct Tet {
  std::vector<float> p, n;
  std::vector<std::uint16_t> i;
  Tet() {
    const float c[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    const int f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    for (const auto& t : f) {
      const float* a = c[t[0]];
      const float* b = c[t[1]];
      const float* d = c[t[2]];
      const float u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
      float nn[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
      const float len = std::sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
      for (int k = 0; k < 3; ++k) {
        for (int x = 0; x < 3; ++x) p.push_back(c[t[k]][x]), n.push_back(nn[x] / len);
        i.push_back(std::uint16_t(i.size()));
      }
    }
  }
  // One primitive of the tetrahedron on mesh 0.
  Gltf gltf() const {
    Gltf g;
    const int pos = g.vec3(p, true), nor = g.vec3(n), idx = g.indices(i);
    g.j["meshes"] =
        json::array({mesh_of({{{"attributes", attributes({{"POSITION", pos}, {"NORMAL", nor}})}, {"indices", idx}}})});
    return g;
  }
};

qa::Rules strict() { return qa::profile("strict").base; }
qa::Rules defaults() { return qa::profile("default").base; }

qa::FileReport check(const std::string& text, const qa::Rules& rules = strict()) {
  return qa::check_file(text, "f.gltf", ".", rules);
}

std::set<std::string> failed(const qa::FileReport& r) {
  std::set<std::string> s;
  for (const auto* c : r.failed()) s.insert(c->name);
  return s;
}

const qa::QaCheck* find(const qa::FileReport& r, const std::string& name, std::size_t primitive = 0) {
  if (primitive < r.primitives.size())
    for (const auto& c : r.primitives[primitive].checks)
      if (c.name == name) return &c;
  for (const auto& c : r.file_checks)
    if (c.name == name) return &c;
  return nullptr;
}

using Set = std::set<std::string>;

}  // namespace

TEST(QaFixtures, ClosedTetrahedronWithSplitVerticesPasses) {
  const auto r = check(Tet().gltf().text());
  EXPECT_EQ(failed(r), Set{});
  EXPECT_EQ(find(r, "attribute_seams")->count, 4u);  // 12 vertices at 4 positions
  EXPECT_NE(find(r, "open_boundaries")->summary.find("0 boundary loops"), std::string::npos);
  EXPECT_EQ(find(r, "nothing_checked")->summary, "4 triangles checked");
}

TEST(QaFixtures, WithoutWeldingTheSeamsWouldBeHoles) {
  auto rules = strict();
  rules.mesh.weld_tolerance = 0;  // exact positions still weld: the split vertices coincide
  EXPECT_EQ(failed(check(Tet().gltf().text(), rules)), Set{});
  Tet t;
  t.p[0] += 1e-4f;  // one corner copy moved 0.1 mm along an edge: a crack and an overlap ...
  EXPECT_EQ(failed(check(t.gltf().text(), rules)), (Set{"open_boundaries", "self_intersections"}));
  rules.mesh.weld_tolerance = 1e-3;  // ... closed by a tolerance of 1.7 mm (times the 1.73 m diagonal)
  EXPECT_EQ(failed(check(t.gltf().text(), rules)), Set{});
}

TEST(QaFixtures, MirroringNodeFlipsTheWindingAsGltfSays) {
  // The mirror image of an outward tetrahedron, drawn by a node with scale -1 on x, faces outward.
  Tet t;
  auto g = t.gltf();
  g.j["nodes"][0]["scale"] = {-1, 1, 1};
  EXPECT_EQ(failed(check(g.text())), Set{});
  // The same node with reversed triangles faces inward: its normals oppose the faces glTF draws.
  for (std::size_t k = 0; k < t.i.size(); k += 3) std::swap(t.i[k + 1], t.i[k + 2]);
  auto h = t.gltf();
  h.j["nodes"][0]["scale"] = {-1, 1, 1};
  const auto r = check(h.text());
  EXPECT_EQ(failed(r), Set{"normal_orientation"});
  EXPECT_EQ(find(r, "normal_orientation")->count, 12u);
}

TEST(QaFixtures, SharedMeshIsCheckedOnceWithItsNodes) {
  auto g = Tet().gltf();
  g.j["nodes"] = {{{"name", "root"}, {"children", {1, 2}}},
                  {{"mesh", 0}, {"name", "a"}},
                  {{"mesh", 0}, {"name", "b"}, {"translation", {5, 0, 0}}}};
  const auto r = check(g.text());
  ASSERT_EQ(r.primitives.size(), 1u);
  EXPECT_EQ(r.primitives[0].nodes, (std::vector<std::string>{"root/a", "root/b"}));
  EXPECT_EQ(r.triangles, 4u);
}

TEST(QaFixtures, MeshesOutsideTheDefaultSceneAreChecked) {
  Tet t;
  auto g = t.gltf();
  const int bad = g.vec3({0, 0, 0, 1, 0, 0, std::nanf(""), 1, 0}, false);
  g.j["meshes"].push_back(mesh_of({{{"attributes", attributes({{"POSITION", bad}})}}}, "elsewhere"));
  g.j["meshes"].push_back(mesh_of({{{"attributes", attributes({{"POSITION", bad}})}}}, "nowhere"));
  g.j["nodes"].push_back({{"mesh", 1}, {"name", "in scene 1"}});
  g.j["scenes"].push_back({{"nodes", {1}}});
  const auto r = check(g.text(), defaults());
  ASSERT_EQ(r.primitives.size(), 3u);
  EXPECT_EQ(r.primitives[1].nodes, std::vector<std::string>{"in scene 1"});
  EXPECT_TRUE(r.primitives[2].nodes.empty());  // referenced by no node: checked in its own frame
  EXPECT_TRUE(find(r, "finite_positions", 1)->fails());
  EXPECT_TRUE(find(r, "finite_positions", 2)->fails());
}

TEST(QaFixtures, NoMeshOrABrokenMeshReferenceIsNotAPass) {
  Gltf g;
  g.j["nodes"] = {{{"name", "empty"}}};
  const auto r = check(g.text(), defaults());
  EXPECT_EQ(failed(r), Set{"nothing_checked"});
  EXPECT_EQ(find(r, "nothing_checked")->summary, "the file has no mesh primitives: nothing to check");
  auto h = Tet().gltf();
  h.j["nodes"][0]["mesh"] = 7;
  const auto broken = check(h.text(), defaults());
  EXPECT_EQ(failed(broken), Set{"references"});  // mesh 0 is still checked, in no scene
  EXPECT_EQ(find(broken, "references")->summary, "n: mesh 7 does not exist");
}

TEST(QaFixtures, StripsAndFansAreTriangulatedPointsAndLinesReported) {
  Gltf g;
  const int pos = g.vec3({0, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0, 1, 2, 0, 0}, true);
  const int nor = g.vec3({0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0});
  g.j["meshes"] = json::array({mesh_of({{{"attributes", attributes({{"POSITION", pos}, {"NORMAL", nor}})}, {"mode", 5}},
                                        {{"attributes", attributes({{"POSITION", pos}})}, {"mode", 0}},
                                        {{"attributes", attributes({{"POSITION", pos}})}, {"mode", 3}}})});
  auto rules = strict();
  rules.max_boundary_loops = 1;
  const auto r = check(g.text(), rules);
  ASSERT_EQ(r.primitives.size(), 3u);
  EXPECT_EQ(r.primitives[0].triangles, 3u);  // 5 strip vertices: 3 triangles, alternate ones reversed
  EXPECT_EQ(failed(r), Set{});               // every strip triangle faces +y, as the normals say
  EXPECT_EQ(find(r, "primitive_mode", 1)->severity, qa::Severity::info);
  EXPECT_NE(find(r, "primitive_mode", 2)->summary.find("a line strip (5 indices)"), std::string::npos);
  EXPECT_EQ(r.triangles, 3u);
  // Points alone: nothing to check is an error.
  g.j["meshes"][0]["primitives"].erase(0);
  EXPECT_EQ(failed(check(g.text(), rules)), Set{"nothing_checked"});
}

TEST(QaFixtures, IndexCountNotAMultipleOfThreeIsAStructureDefect) {
  Tet t;
  t.i.pop_back();
  const auto r = check(t.gltf().text());
  EXPECT_EQ(failed(r), (Set{"structure", "nothing_checked"}));
  EXPECT_NE(find(r, "structure")->summary.find("11 indices, not a multiple of 3"), std::string::npos);
}

TEST(QaFixtures, SparseAccessorsAreAppliedAndCheckedForRange) {
  Gltf g;
  const int base = g.vec3({0, 0, 0, 1, 0, 0, 0, 0, 1}, false);
  const int idx = g.add(std::vector<std::uint16_t>{2}, "SCALAR", 5123);
  const int val = g.vec3({0, 0, 2});  // the third vertex moves to z = 2
  auto& a = g.j["accessors"][base];
  a["min"] = {0, 0, 0}, a["max"] = {1, 0, 2};
  a["sparse"] = {{"count", 1},
                 {"indices", {{"bufferView", g.j["accessors"][idx]["bufferView"]}, {"componentType", 5123}}},
                 {"values", {{"bufferView", g.j["accessors"][val]["bufferView"]}}}};
  g.j["meshes"] = json::array({mesh_of({{{"attributes", attributes({{"POSITION", base}})}}})});
  auto rules = defaults();
  const auto r = check(g.text(), rules);
  EXPECT_EQ(failed(r), Set{});  // position_bounds passes only with the sparse value applied
  g.j["accessors"][base]["sparse"]["count"] = 1;
  g.bin[std::size_t(g.j["bufferViews"][g.j["accessors"][idx]["bufferView"].get<int>()]["byteOffset"].get<int>())] =
      9;  // index 9 of 3
  const auto bad = check(g.text(), rules);
  EXPECT_EQ(failed(bad), (Set{"structure", "nothing_checked"}));
  EXPECT_NE(find(bad, "structure")->summary.find("sparse index 9 is past the 3 elements"), std::string::npos)
      << find(bad, "structure")->summary;
}

TEST(QaFixtures, SkinWeightsAndJointsAreChecked) {
  auto skinned = [](std::vector<float> weights, float joint) {
    Tet t;
    auto g = t.gltf();
    std::vector<std::uint8_t> joints;
    for (std::size_t v = 0; v < 12; ++v) joints.insert(joints.end(), {std::uint8_t(joint), 0, 0, 0});
    std::vector<float> w;
    for (std::size_t v = 0; v < 12; ++v) w.insert(w.end(), weights.begin(), weights.end());
    const int j = g.add(joints, "VEC4", 5121, false, 4), wi = g.vec4(w);
    auto& attrs = g.j["meshes"][0]["primitives"][0]["attributes"];
    attrs["JOINTS_0"] = j, attrs["WEIGHTS_0"] = wi;
    g.j["nodes"] = {{{"mesh", 0}, {"skin", 0}, {"name", "body"}}, {{"name", "hip"}}, {{"name", "knee"}}};
    g.j["scenes"][0]["nodes"] = {0, 1};
    g.j["nodes"][1]["children"] = {2};
    g.j["skins"] = {{{"joints", {1, 2}}}};
    return g.text();
  };
  auto ok = check(skinned({0.75f, 0.25f, 0, 0}, 1));
  EXPECT_EQ(failed(ok), Set{});
  EXPECT_NE(find(ok, "skin")->summary.find("the skin's 2 joints"), std::string::npos);
  auto r = check(skinned({0.75f, 0.5f, 0, 0}, 1));
  EXPECT_EQ(failed(r), Set{"skin"});
  EXPECT_EQ(find(r, "skin")->count, 12u);
  EXPECT_DOUBLE_EQ(*find(r, "skin")->findings[0].value, 1.25);
  r = check(skinned({1, 0, 0, 0}, 2));  // joint 2 of a 2-joint skin
  EXPECT_EQ(failed(r), Set{"skin"});
  EXPECT_DOUBLE_EQ(*find(r, "skin")->findings[0].value, 2.0);
}

TEST(QaFixtures, MorphTargetsTangentsAndColoursAreChecked) {
  Tet t;
  auto g = t.gltf();
  const int short_target = g.vec3({0, 0, 0, 0, 0, 0});  // 2 values for 12 vertices
  g.j["meshes"][0]["primitives"][0]["targets"] = {{{"POSITION", short_target}}};
  auto r = check(g.text());
  EXPECT_EQ(failed(r), Set{"morph_targets"});
  EXPECT_NE(find(r, "morph_targets")->summary.find("target 0 POSITION: 2 values for 12 vertices"), std::string::npos);

  g = t.gltf();
  std::vector<float> tangent;
  for (int v = 0; v < 12; ++v) tangent.insert(tangent.end(), {1, 0, 0, v == 5 ? 0.0f : 1.0f});
  g.j["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = g.vec4(tangent);
  r = check(g.text());
  EXPECT_EQ(failed(r), Set{"tangents"});
  EXPECT_EQ(find(r, "tangents")->findings[0].elements, std::vector<std::uint64_t>{5});

  g = t.gltf();
  std::vector<float> colour(36, 0.5f);
  colour[7] = 1.5f;
  g.j["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = g.vec3(colour);
  r = check(g.text(), defaults());
  EXPECT_TRUE(r.passed());  // a warning by default
  EXPECT_EQ(find(r, "colors")->severity, qa::Severity::warning);
  EXPECT_EQ(find(r, "colors")->count, 1u);
}

TEST(QaFixtures, DuplicatesMustAgreeInEveryAttribute) {
  // Two copies of each vertex that differ only in TEXCOORD_1 are seams, not duplicates.
  Tet t;
  auto g = t.gltf();
  std::vector<float> uv1(24, 0.0f);
  for (std::size_t v = 0; v < 12; ++v) uv1[2 * v] = float(v);
  g.j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_1"] = g.add(uv1, "VEC2", 5126, false, 2);
  // Duplicate the first triangle's corners as unused vertices with the same everything.
  EXPECT_EQ(find(check(g.text()), "duplicate_vertices")->count, 0u);
  Tet d;
  for (int k = 0; k < 9; ++k) d.p.push_back(d.p[std::size_t(k)]), d.n.push_back(d.n[std::size_t(k)]);
  auto h = d.gltf();
  const auto r = check(h.text());
  EXPECT_EQ(find(r, "duplicate_vertices")->count, 3u);
}

TEST(QaFixtures, SelfIntersectionReportsTheSegment) {
  Gltf g;
  // A flat triangle at y = 0 and a vertical one piercing it along x = 1, z from -1 to 0.5.
  const int pos = g.vec3({0, 0, 0, 2, 0, 0, 1, 0, -2, 1, -1, -1, 1, 1, -1, 1, 0, 1}, true);
  g.j["meshes"] = json::array({mesh_of({{{"attributes", attributes({{"POSITION", pos}})}}})});
  const auto r = check(g.text(), defaults());
  const auto* c = find(r, "self_intersections");
  ASSERT_EQ(c->count, 1u);
  EXPECT_EQ(c->severity, qa::Severity::warning);
  const auto& f = c->findings[0];
  ASSERT_TRUE(f.position && f.to);
  const auto [a, b] = std::minmax((*f.position)[2], (*f.to)[2]);
  EXPECT_DOUBLE_EQ((*f.position)[0], 1.0);
  EXPECT_DOUBLE_EQ((*f.position)[1], 0.0);
  EXPECT_DOUBLE_EQ(a, -1.0);  // where the vertical triangle's lower edge ... meets y = 0
  EXPECT_DOUBLE_EQ(b, 0.0);   // ... and where its upper edges cross the flat one's far side
  // Switched off, the check is neither run nor reported.
  auto off = defaults();
  off.severity["self_intersections"] = qa::Severity::off;
  EXPECT_EQ(find(check(g.text(), off), "self_intersections"), nullptr);
}

TEST(QaFixtures, ImagesAreReadOrReportedMissing) {
  Tet t;
  auto g = t.gltf();
  // A 3 x 2 PNG header is all QA reads.
  const std::string png = std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\0\x03\0\0\0\x02\x08\x02\0\0\0", 29);
  g.j["images"] = {{{"uri", "data:image/png;base64," + wstest::base64(png)}}, {{"uri", "missing%20texture.png"}}};
  const auto r = check(g.text());
  EXPECT_EQ(failed(r), Set{"images"});
  EXPECT_EQ(find(r, "images")->count, 1u);
  EXPECT_NE(find(r, "images")->summary.find("the external file 'missing%20texture.png' cannot be read"),
            std::string::npos);
  g.j["images"].erase(1);
  const auto ok = check(g.text());
  EXPECT_EQ(failed(ok), Set{});
  EXPECT_EQ(find(ok, "images")->summary, "1 images, 6e-06 Mpixels, headers read");
}

TEST(QaFixtures, RulesOverridesByGlob) {
  const auto set = qa::parse_rules(json::parse(R"({
    "max_triangles": 1000,
    "checks": {"self_intersections": "error"},
    "overrides": [{"match": "props/**", "max_boundary_loops": 0, "checks": {"open_boundaries": "error"}},
                  {"match": ["foliage/**", "**/*_card.glb"], "checks": {"open_boundaries": "off", "self_intersections": "info"}}]})"),
                                   "rules.json");
  EXPECT_EQ(set.for_path("props/chair.glb").of("open_boundaries"), qa::Severity::error);
  EXPECT_EQ(set.for_path("props/deep/er/lamp.glb").of("self_intersections"), qa::Severity::error);
  EXPECT_EQ(set.for_path("foliage/fern.glb").of("open_boundaries"), qa::Severity::off);
  EXPECT_EQ(set.for_path("rocks/moss_card.glb").of("self_intersections"), qa::Severity::info);
  EXPECT_EQ(set.for_path("rocks/boulder.glb").of("open_boundaries"), qa::Severity::info);
  EXPECT_EQ(set.for_path("rocks/boulder.glb").mesh.max_triangles, 1000u);
  EXPECT_TRUE(qa::glob_match("**", "a/b/c.glb"));
  EXPECT_TRUE(qa::glob_match("*.glb", "c.glb"));
  EXPECT_FALSE(qa::glob_match("*.glb", "a/c.glb"));
  EXPECT_TRUE(qa::glob_match("a/**/c.glb", "a/c.glb"));
  EXPECT_TRUE(qa::glob_match("a/?/c.glb", "a/b/c.glb"));
  EXPECT_FALSE(qa::glob_match("a/?/c.glb", "a/bb/c.glb"));
}

// Coplanar neighbours (a fan in the tilted plane x + y + z = 0, exact in
// doubles): a clean fan has no crossing; a triangle folded back over its edge
// neighbour, or lying over a fan triangle it shares only the centre with, does.
TEST(QaFixtures, CoplanarNeighboursCrossOnlyWhereTheyOverlap) {
  const std::vector<qa::Vec> ring = {{2, -1, -1}, {1, 1, -2}, {-1, 2, -1}, {-2, 1, 1}, {-1, -1, 2}, {1, -2, 1}};
  auto fan = [&](std::vector<mesh::Triangle> extra, std::vector<qa::Vec> more) {
    std::vector<qa::Vec> p = {{0, 0, 0}};
    p.insert(p.end(), ring.begin(), ring.end());
    p.insert(p.end(), more.begin(), more.end());
    std::vector<mesh::Triangle> t;
    for (std::uint32_t k = 0; k < 6; ++k) t.push_back({0, 1 + k, 1 + (k + 1) % 6});
    t.insert(t.end(), extra.begin(), extra.end());
    return qa::self_intersections(p, t);
  };
  EXPECT_TRUE(fan({}, {}).empty());
  // Vertex 7 = (1, 0, -1) lies inside triangle 0's wedge: (1, 0, 7) shares the edge 0-1 and folds onto triangle 0.
  EXPECT_EQ(fan({{1, 0, 7}}, {{1, 0, -1}}), (std::vector<std::pair<std::size_t, std::size_t>>{{0, 6}}));
  // (0, 8, 7) with 7 = (3, 0, -3) and 8 = (5, -1, -4): only the centre shared, over triangles 0 (and beyond the ring).
  const auto over = fan({{0, 8, 7}}, {{3, 0, -3}, {5, -1, -4}});
  ASSERT_FALSE(over.empty());
  EXPECT_EQ(over.front(), (std::pair<std::size_t, std::size_t>{0, 6}));
  // The same triangle lifted off the plane (x + y + z = 1 at both far corners): it only touches the centre.
  EXPECT_TRUE(fan({{0, 8, 7}}, {{3, 0, -2}, {5, -1, -3}}).empty());
}
